#pragma once
// Whether a camera could have seen a point: the depth image tells an object hidden behind
// something nearer (an arm passing in front of it) from one that is in plain view but was not
// found. An object known to be hidden keeps its estimate; one in plain view and not found does not.

#include <Eigen/Geometry>
#include <vector>

#include "narrate/perception/calibration.hpp"
#include "narrate/perception/camera_frame.hpp"

namespace narrate::perception {

/// What a frame's depth says about a point.
enum class Visibility {
  Visible,    ///< the depth around its image reaches it (or beyond): it would have been seen
  Hidden,     ///< most of the depth around its image is nearer: something stands in front
  OutOfView,  ///< behind the camera or outside the image
  Unknown     ///< too few depth returns there to tell (or a colour-only camera)
};

/// Looks at the depth within `radius_m` (projected) of the image of world point `point`, the
/// centre of an object of that radius: Hidden when more than half the returns are nearer than
/// the object's own surface could be (by more than 2 radius_m + 1 cm).
Visibility visibility(const CameraFrame& frame, const CameraCalibration& calibration,
                      const Eigen::Vector3d& point, double radius_m);

/// The robot self-filter: removes (sets to no return) every depth pixel of `frame` that lies at
/// or behind a known surface — `surface_m`, the depth of the robot's own links rendered from
/// its model at the measured joint state and the calibrated camera pose (0: none there), row
/// major at the frame's size — less `tolerance_m`, within `grow_px` pixels of that surface's
/// silhouette (a calibration a pixel off, mixed edge pixels). An object held in front of the
/// links keeps its depth. Returns the pixels removed; InputError for a size mismatch.
long remove_known_surface(CameraFrame& frame, const std::vector<float>& surface_m,
                          double tolerance_m, int grow_px);

}  // namespace narrate::perception
