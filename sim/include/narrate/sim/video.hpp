#pragma once
// Episode videos: RGB frames piped to the ffmpeg program, encoded as H.264 mp4.

#include <memory>
#include <string>

#include "narrate/sim/render.hpp"

namespace narrate::sim {

/// Writes frames of one size to an mp4 file through an `ffmpeg` child process. Not copyable.
class VideoWriter {
 public:
  /// Starts ffmpeg (found on PATH, or `ffmpeg` given as a path); throws InputError when it
  /// cannot be started or the size is not positive.
  VideoWriter(const std::string& path, int width, int height, double fps = 30.0,
              const std::string& ffmpeg = "ffmpeg");
  ~VideoWriter();  ///< closes the file if close() was not called (errors are logged, not thrown)
  VideoWriter(VideoWriter&&) noexcept;
  VideoWriter& operator=(VideoWriter&&) noexcept;

  /// Appends a frame; throws InputError on a size mismatch or when ffmpeg has gone away.
  void write(const RgbImage& frame);
  /// Finishes the file and waits for ffmpeg; throws InputError when ffmpeg failed.
  void close();
  int frames() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace narrate::sim
