#pragma once
// Whether a camera could have seen a point: the depth image tells an object hidden behind
// something nearer (an arm passing in front of it) from one that is in plain view but was not
// found. An object known to be hidden keeps its estimate; one in plain view and not found does not.

#include <Eigen/Geometry>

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

}  // namespace narrate::perception
