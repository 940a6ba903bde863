// The frames travel over a Unix socket pair rather than a pipe: send() with MSG_NOSIGNAL reports
// a dead ffmpeg as an error instead of raising SIGPIPE in the whole process.

#include "narrate/sim/video.hpp"

#include <spawn.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <sstream>
#include <vector>

#include "narrate/core/error.hpp"

extern char** environ;

namespace narrate::sim {

struct VideoWriter::Impl {
  std::string path;
  int width = 0, height = 0;
  int fd = -1;
  pid_t pid = -1;
  int frames = 0;

  void finish(bool throw_on_error) {
    if (fd >= 0) {
      ::close(fd);
      fd = -1;
    }
    if (pid < 0) return;
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    pid = -1;
    const bool ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
    if (!ok) {
      const std::string msg = "ffmpeg failed writing '" + path + "' (exit status " +
                              std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) + ")";
      if (throw_on_error) throw InputError(msg);
      spdlog::error("{}", msg);
    }
  }
};

VideoWriter::VideoWriter(const std::string& path, int width, int height, double fps,
                         const std::string& ffmpeg)
    : impl_(std::make_unique<Impl>()) {
  if (width <= 0 || height <= 0 || !(fps > 0.0))
    throw InputError("video '" + path + "': size and frame rate must be positive");
  impl_->path = path;
  impl_->width = width;
  impl_->height = height;
  int sv[2];
  if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0)
    throw InputError(std::string("video: cannot create a socket pair: ") + std::strerror(errno));
  std::ostringstream size, rate;
  size << width << "x" << height;
  rate << fps;
  // yuv420p needs even sizes: pad by one pixel when odd.
  std::vector<std::string> args = {ffmpeg,
                                   "-nostdin",
                                   "-y",
                                   "-loglevel",
                                   "error",
                                   "-f",
                                   "rawvideo",
                                   "-pixel_format",
                                   "rgb24",
                                   "-video_size",
                                   size.str(),
                                   "-framerate",
                                   rate.str(),
                                   "-i",
                                   "pipe:0",
                                   "-vf",
                                   "pad=ceil(iw/2)*2:ceil(ih/2)*2",
                                   "-c:v",
                                   "libx264",
                                   "-preset",
                                   "veryfast",
                                   "-crf",
                                   "20",
                                   "-pix_fmt",
                                   "yuv420p",
                                   "-movflags",
                                   "+faststart",
                                   path};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, sv[1], 0);  // dup2 drops CLOEXEC on fd 0
  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, ffmpeg.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(sv[1]);
  if (rc != 0) {
    ::close(sv[0]);
    throw InputError("video: cannot start '" + ffmpeg + "' (" + std::strerror(rc) +
                     "); install the Debian package ffmpeg");
  }
  impl_->fd = sv[0];
  impl_->pid = pid;
}

VideoWriter::~VideoWriter() {
  if (impl_) impl_->finish(false);
}
VideoWriter::VideoWriter(VideoWriter&&) noexcept = default;
VideoWriter& VideoWriter::operator=(VideoWriter&&) noexcept = default;

void VideoWriter::write(const RgbImage& frame) {
  Impl& v = *impl_;
  if (v.fd < 0) throw InputError("video '" + v.path + "' is closed");
  if (frame.width != v.width || frame.height != v.height ||
      frame.pixels.size() != 3 * static_cast<std::size_t>(v.width) * v.height)
    throw InputError("video '" + v.path + "': frame is " + std::to_string(frame.width) + "x" +
                     std::to_string(frame.height) + ", the video is " + std::to_string(v.width) +
                     "x" + std::to_string(v.height));
  const std::uint8_t* p = frame.pixels.data();
  std::size_t left = frame.pixels.size();
  while (left > 0) {
    const ssize_t n = send(v.fd, p, left, MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string why = std::strerror(errno);
      v.finish(false);
      throw InputError("video '" + v.path + "': ffmpeg stopped reading (" + why + ")");
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  ++v.frames;
}

void VideoWriter::close() { impl_->finish(true); }

int VideoWriter::frames() const { return impl_->frames; }

}  // namespace narrate::sim
