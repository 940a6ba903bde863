#pragma once
// ArUco markers (OpenCV's DICT_4X4_50, as the renderer draws them) in a colour image, and the
// pose of a square marker by PnP (OpenCV's SOLVEPNP_IPPE_SQUARE).

#include <Eigen/Geometry>
#include <array>
#include <memory>
#include <optional>
#include <vector>

#include "narrate/core/camera.hpp"
#include "narrate/perception/camera_frame.hpp"

namespace narrate::perception {

/// The four image corners of one marker, in OpenCV's order (top-left, top-right, bottom-right,
/// bottom-left of the marker as printed), pixels (u right, v down).
struct MarkerCorners {
  int id = -1;
  std::array<Eigen::Vector2d, 4> corners;
};

/// A marker's pose in the camera's optical frame (x right, y down, z forward, m): the marker
/// frame has its origin at the marker's centre, x to the right and y up of the printed marker,
/// z out of it. `reprojection_px`: RMS distance of the four corners to their reprojections.
/// A small marker seen nearly head-on has two poses that fit almost equally well (the tilt's
/// sign is ambiguous): the other one is kept for the fusion to decide.
struct MarkerPose {
  Eigen::Isometry3d camera_from_marker = Eigen::Isometry3d::Identity();
  double reprojection_px = 0.0;
  std::optional<Eigen::Isometry3d> alternative;
  double alternative_reprojection_px = 0.0;
};

/// Finds markers of DICT_4X4_50 with sub-pixel corners. Keeps OpenCV's detector between
/// frames; use one per thread.
class MarkerDetector {
 public:
  /// `corner_window_px`: half-size of the sub-pixel corner refinement window, px. 2 keeps it on
  /// the border of the cubes' 20-30 px markers (3 reached past it and biased the corners).
  explicit MarkerDetector(int corner_window_px = 2);
  ~MarkerDetector();
  MarkerDetector(MarkerDetector&&) noexcept;
  MarkerDetector& operator=(MarkerDetector&&) noexcept;

  /// The markers in an rgb8/bgr8 image (not validated here: see validate_frame).
  std::vector<MarkerCorners> detect(const ColorImage& image) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The pose of a square marker of side `marker_length` (m, black border included) seen at
/// `corners` by an undistorted pinhole camera; nothing when PnP fails.
std::optional<MarkerPose> square_marker_pose(const MarkerCorners& corners,
                                             const PinholeIntrinsics& intrinsics,
                                             double marker_length);

/// The marker's corners in its own frame (z = 0), in the detector's corner order.
std::array<Eigen::Vector3d, 4> marker_corner_points(double marker_length);

}  // namespace narrate::perception
