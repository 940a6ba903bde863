#pragma once
// The simulator's cameras are the shared pinhole model of narrate/core (OpenCV axes: x right,
// y down, z forward), so perception uses rendered intrinsics and poses as they are.

#include <string>

#include "narrate/core/camera.hpp"
#include "narrate/sim/geometry.hpp"

namespace narrate::sim {

using Camera = narrate::PinholeCamera;
using Intrinsics = narrate::PinholeIntrinsics;

/// A camera at `eye` looking at `target`, image up roughly along `up`, vertical field of view in
/// degrees, principal point at the image centre.
Camera look_at(const std::string& name, const Vec3& eye, const Vec3& target, int width = 640,
               int height = 480, double fov_y_deg = 45.0, const Vec3& up = Vec3::UnitZ());

}  // namespace narrate::sim
