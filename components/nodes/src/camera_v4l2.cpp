// A V4L2 camera through OpenCV's VideoCapture (colour only). OpenCV stays in this file.

#include <sys/stat.h>

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include "camera_source.hpp"
#include "narrate/core/error.hpp"

namespace narrate::nodes {
namespace {

class V4l2Frames final : public FrameSource {
 public:
  V4l2Frames(const std::string& device, const perception::CameraInfo& info,
             const std::string& camera)
      : device_(device), info_(info), camera_(camera) {
    struct stat st {};
    if (stat(device.c_str(), &st) != 0) throw InputError("v4l2:" + device + ": no such device");
    if (!capture_.open(device, cv::CAP_V4L2))
      throw InputError("v4l2:" + device + ": cannot open it as a V4L2 capture device");
    capture_.set(cv::CAP_PROP_FRAME_WIDTH, info.width);
    capture_.set(cv::CAP_PROP_FRAME_HEIGHT, info.height);
  }

  std::optional<perception::CameraFrame> next() override {
    cv::Mat bgr;
    if (!capture_.read(bgr) || bgr.empty()) return std::nullopt;  // the device went away
    if (bgr.type() != CV_8UC3)
      throw InputError("v4l2:" + device_ + ": frames are not 8-bit colour");
    if (bgr.cols != info_.width || bgr.rows != info_.height)
      throw InputError("v4l2:" + device_ + ": frames are " + std::to_string(bgr.cols) + "x" +
                       std::to_string(bgr.rows) + " but the camera info is " +
                       std::to_string(info_.width) + "x" + std::to_string(info_.height));
    perception::CameraFrame f;
    f.camera = camera_;
    f.info = info_;
    f.color.width = bgr.cols;
    f.color.height = bgr.rows;
    f.color.encoding = "bgr8";  // OpenCV's order, as sensor_msgs names it
    f.color.step = 3 * bgr.cols;
    f.color.data.resize(static_cast<std::size_t>(f.color.step) * bgr.rows);
    for (int v = 0; v < bgr.rows; ++v)
      std::copy(bgr.ptr<std::uint8_t>(v), bgr.ptr<std::uint8_t>(v) + f.color.step,
                f.color.data.begin() + static_cast<std::ptrdiff_t>(v) * f.color.step);
    return f;
  }
  bool has_depth() const override { return false; }

 private:
  std::string device_;
  perception::CameraInfo info_;
  std::string camera_;
  cv::VideoCapture capture_;
};

}  // namespace

std::unique_ptr<FrameSource> v4l2_frames(const std::string& device,
                                         const perception::CameraInfo& info,
                                         const std::string& camera) {
  return std::make_unique<V4l2Frames>(device, info, camera);
}

}  // namespace narrate::nodes
