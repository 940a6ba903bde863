#pragma once
// What a camera delivers: images and camera info with the fields of ROS 2's sensor_msgs/Image
// and sensor_msgs/CameraInfo, so a real camera driver's stream maps onto these without
// conversion. Every frame is checked before perception reads it.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "narrate/core/camera.hpp"

namespace narrate::perception {

/// The fields of sensor_msgs/CameraInfo that describe the optics (ROS conventions: k and p
/// row-major, pixel centres at integer coordinates).
struct CameraInfo {
  int width = 0;
  int height = 0;
  std::string distortion_model = "plumb_bob";
  std::vector<double> d;                                         ///< distortion coefficients
  std::array<double, 9> k{0, 0, 0, 0, 0, 0, 0, 0, 1};            ///< fx 0 cx; 0 fy cy; 0 0 1
  std::array<double, 9> r{1, 0, 0, 0, 1, 0, 0, 0, 1};            ///< rectification
  std::array<double, 12> p{0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0};  ///< projection 3x4

  /// Camera info of an undistorted pinhole camera.
  static CameraInfo from(const PinholeIntrinsics& intrinsics);
  /// Checks every field and returns the pinhole intrinsics; throws InputError naming the field
  /// (`WHERE.k[0] (fx): must be finite and > 0, found nan`).
  PinholeIntrinsics intrinsics(const std::string& where = "camera_info") const;
};

/// Parses CameraInfo from JSON text with the ROS field names (`width`, `height`,
/// `distortion_model`, `d`, `k`, `r`, `p`); `r` and `p` may be left out. Unknown keys are errors.
CameraInfo parse_camera_info_json(const std::string& text, const std::string& where);
/// CameraInfo as JSON text (the format parse_camera_info_json reads).
std::string camera_info_json(const CameraInfo& info);

/// A colour image as sensor_msgs/Image carries it (`rgb8` or `bgr8`, row-major, `step` bytes a
/// row).
struct ColorImage {
  int width = 0;
  int height = 0;
  std::string encoding = "rgb8";
  int step = 0;  ///< bytes per row; 0 means width * 3
  std::vector<std::uint8_t> data;
};

/// A depth image as RealSense drivers publish it: `16UC1`, millimetres, 0 = no return.
struct DepthImageMm {
  int width = 0;
  int height = 0;
  std::string encoding = "16UC1";
  std::vector<std::uint16_t> data;
};

/// One camera's frame: colour, optional depth (empty: a colour-only camera, markers only), the
/// camera info, the camera's name and the time it was taken (s).
struct CameraFrame {
  std::string camera;
  double stamp = 0.0;
  CameraInfo info;
  ColorImage color;
  DepthImageMm depth;
  bool has_depth() const { return !depth.data.empty(); }
};

/// Checks a frame (names, encodings, sizes against the camera info, intrinsics) and returns its
/// intrinsics; throws InputError naming the camera and the field (`camera 'front': color.width:
/// 320 but camera_info.width is 640`).
PinholeIntrinsics validate_frame(const CameraFrame& frame);

/// Reads an 8-bit colour image file (PNG, JPEG, ...) as rgb8; throws InputError naming the path.
ColorImage read_color_image(const std::string& path);
/// Reads a 16-bit depth PNG (millimetres); throws InputError naming the path.
DepthImageMm read_depth_image(const std::string& path);
/// How a colour image's bytes lie: channel order and bytes per row.
struct ColorLayout {
  bool bgr = false;      ///< bgr8 (else rgb8)
  std::size_t step = 0;  ///< bytes per row, padding included
  std::size_t row = 0;   ///< bytes of pixels per row (3 * width)
};
/// The layout of `image`. Throws InputError naming `what` for an encoding other than rgb8 or
/// bgr8, a size <= 0 or fewer bytes than the size says.
ColorLayout color_layout(const ColorImage& image, const std::string& what);
/// A colour image (rgb8 or bgr8, rows padded or not) as PNG bytes. Throws InputError naming
/// `what` for another encoding or fewer bytes than its size says.
std::vector<std::uint8_t> encode_png(const ColorImage& image, const std::string& what);

}  // namespace narrate::perception
