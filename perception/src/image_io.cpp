// Image files through OpenCV: colour as rgb8, 16-bit depth PNGs as 16UC1 millimetres.

#include <cstring>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cv_images.hpp"
#include "narrate/core/error.hpp"
#include "narrate/perception/camera_frame.hpp"

namespace narrate::perception {

ColorImage detail::to_color_image(const cv::Mat& rgb) {
  ColorImage img;
  img.width = rgb.cols;
  img.height = rgb.rows;
  img.encoding = "rgb8";
  img.step = 3 * rgb.cols;
  img.data.resize(static_cast<std::size_t>(img.step) * img.height);
  for (int y = 0; y < rgb.rows; ++y)
    std::memcpy(&img.data[static_cast<std::size_t>(y) * img.step], rgb.ptr(y), img.step);
  return img;
}

ColorImage read_color_image(const std::string& path) {
  cv::Mat bgr;
  try {
    bgr = cv::imread(path, cv::IMREAD_COLOR);
  } catch (const cv::Exception& e) {
    throw InputError("cannot read image '" + path + "': " + e.what());
  }
  if (bgr.empty()) throw InputError("cannot read image '" + path + "' (missing or not an image)");
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return detail::to_color_image(rgb);
}

DepthImageMm read_depth_image(const std::string& path) {
  cv::Mat mm;
  try {
    mm = cv::imread(path, cv::IMREAD_ANYDEPTH);
  } catch (const cv::Exception& e) {
    throw InputError("cannot read depth image '" + path + "': " + e.what());
  }
  if (mm.empty()) throw InputError("cannot read depth image '" + path + "'");
  if (mm.type() != CV_16UC1)
    throw InputError("depth image '" + path + "' is not a 16-bit single-channel image (16UC1, mm)");
  DepthImageMm d;
  d.width = mm.cols;
  d.height = mm.rows;
  d.data.resize(static_cast<std::size_t>(d.width) * d.height);
  for (int y = 0; y < mm.rows; ++y)
    std::memcpy(&d.data[static_cast<std::size_t>(y) * d.width], mm.ptr(y), 2 * d.width);
  return d;
}

ColorLayout color_layout(const ColorImage& image, const std::string& what) {
  ColorLayout l;
  l.bgr = image.encoding == "bgr8";
  if (!l.bgr && image.encoding != "rgb8")
    throw InputError(what + " is " + image.encoding + ", not rgb8 or bgr8");
  if (image.width <= 0 || image.height <= 0)
    throw InputError(what + " is " + std::to_string(image.width) + " x " +
                     std::to_string(image.height) + " pixels");
  l.row = 3 * static_cast<std::size_t>(image.width);
  l.step = image.step > 0 ? static_cast<std::size_t>(image.step) : l.row;
  if (l.step < l.row || image.data.size() < l.step * static_cast<std::size_t>(image.height - 1) + l.row)
    throw InputError(what + " holds fewer bytes than its size says");
  return l;
}

std::vector<std::uint8_t> encode_png(const ColorImage& image, const std::string& what) {
  const ColorLayout l = color_layout(image, what);
  const bool bgr = l.bgr;
  const std::size_t step = l.step;
  // A view of the caller's rows (OpenCV's constructor takes a non-const pointer, never writes).
  const cv::Mat view(image.height, image.width, CV_8UC3,
                     const_cast<std::uint8_t*>(image.data.data()), step);
  cv::Mat ordered;
  if (bgr)
    ordered = view;
  else
    cv::cvtColor(view, ordered, cv::COLOR_RGB2BGR);
  std::vector<std::uint8_t> bytes;
  bool ok = false;
  try {
    ok = cv::imencode(".png", ordered, bytes);
  } catch (const cv::Exception& e) {
    throw InputError("cannot encode " + what + " as a PNG: " + e.what());
  }
  if (!ok) throw InputError("cannot encode " + what + " as a PNG (OpenCV has no PNG encoder)");
  return bytes;
}

}  // namespace narrate::perception
