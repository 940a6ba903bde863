#pragma once
// Pinhole camera model shared by the renderer (simulated cameras) and perception (real ones).

#include <Eigen/Geometry>
#include <optional>
#include <string>

namespace narrate {

/// Intrinsics of an undistorted pinhole camera, pixels; (u, v) = (column, row), origin top-left.
struct PinholeIntrinsics {
  int width = 640;
  int height = 480;
  double fx = 615.0;
  double fy = 615.0;
  double cx = 319.5;
  double cy = 239.5;

  /// Intrinsics for a horizontal field of view (radians) and image size, square pixels.
  static PinholeIntrinsics from_fov(int width, int height, double horizontal_fov);
  /// Intrinsics for a vertical field of view (radians) and image size, square pixels.
  static PinholeIntrinsics from_vertical_fov(int width, int height, double vertical_fov);
  /// The same view at another resolution (focal lengths and principal point scaled).
  PinholeIntrinsics scaled(int new_width, int new_height) const;
  /// Throws InputError naming the bad field (non-positive size or focal length, ...).
  void validate(const std::string& where = "camera") const;
};

/// A camera: intrinsics and the pose of its optical frame in the world (x right, y down,
/// z forward, as OpenCV and ROS optical frames).
struct PinholeCamera {
  std::string name;
  PinholeIntrinsics intrinsics;
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();

  /// A camera at `eye` looking at `target` with the image's up direction close to `up`.
  static PinholeCamera look_at(std::string name, const PinholeIntrinsics& intrinsics,
                               const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                               const Eigen::Vector3d& up = Eigen::Vector3d::UnitZ());

  /// The same camera at another resolution.
  PinholeCamera resized(int width, int height) const;
  /// Pixel of a world point, or nothing when it is behind the camera.
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& world) const;
  /// World point seen at pixel (u, v) with metric depth along the optical axis.
  Eigen::Vector3d unproject(double u, double v, double depth) const;
};

}  // namespace narrate
