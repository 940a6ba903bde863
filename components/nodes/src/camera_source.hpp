#pragma once
// Where a camera participant's frames come from when it is not the simulator's: a recorded
// sequence or a V4L2 device (OpenCV, behind camera_v4l2.cpp), read one frame at a time.

#include <memory>
#include <optional>
#include <string>

#include "narrate/perception/camera_frame.hpp"

namespace narrate::nodes {

/// A camera's frames one after the other (stamps are the player's to set).
class FrameSource {
 public:
  virtual ~FrameSource() = default;
  /// The next frame; nullopt at the end. Throws InputError for a frame that cannot be read.
  virtual std::optional<perception::CameraFrame> next() = 0;
  /// False for a colour-only camera (no depth topic).
  virtual bool has_depth() const = 0;
};

/// A recorded sequence in `dir`: camera_info.json (perception::parse_camera_info_json's format)
/// and frames NNNNNN_color.png + NNNNNN_depth.png (16-bit, mm) in name order. Throws InputError
/// naming the path for a missing or bad file.
std::unique_ptr<FrameSource> recorded_frames(const std::string& dir, const std::string& camera);

/// A V4L2 device (/dev/videoN) through OpenCV, colour only, with the camera's own `info`
/// (its intrinsics are never guessed). Throws InputError naming the device when it is missing
/// or cannot be opened.
std::unique_ptr<FrameSource> v4l2_frames(const std::string& device,
                                         const perception::CameraInfo& info,
                                         const std::string& camera);

}  // namespace narrate::nodes
