#pragma once
// Between OpenCV images and the library's ROS-style ones, private to the library (OpenCV stays
// out of the public headers).

#include <opencv2/core.hpp>

#include "narrate/perception/camera_frame.hpp"

namespace narrate::perception::detail {

/// An 8-bit, 3-channel RGB cv::Mat as an rgb8 image (rows packed: step = 3 * width).
ColorImage to_color_image(const cv::Mat& rgb);

}  // namespace narrate::perception::detail
