#include "narrate/perception/visibility.hpp"

#include <algorithm>
#include <cmath>

namespace narrate::perception {

Visibility visibility(const CameraFrame& frame, const CameraCalibration& calibration,
                      const Eigen::Vector3d& point, double radius_m) {
  if (!frame.has_depth()) return Visibility::Unknown;
  const PinholeIntrinsics k = calibration.info.intrinsics("camera '" + frame.camera + "'");
  const Eigen::Vector3d p = calibration.world_from_camera.inverse() * point;
  if (!(p.z() > 0.05)) return Visibility::OutOfView;
  const double u = k.fx * p.x() / p.z() + k.cx, v = k.fy * p.y() / p.z() + k.cy;
  if (u < 0 || v < 0 || u > k.width - 1 || v > k.height - 1) return Visibility::OutOfView;
  // A window of the object's projected radius, at most 15 px, every other pixel.
  const int r = std::clamp(static_cast<int>(k.fx * radius_m / p.z()), 1, 15);
  int returns = 0, nearer = 0;
  // Nearer than the object's own front could be (its faces lie within radius_m of the point,
  // up to sqrt(2) radius_m at a corner), with a centimetre to spare: something else.
  const double near_mm = (p.z() - 2.0 * radius_m - 0.01) * 1000.0;
  for (int y = static_cast<int>(v) - r; y <= static_cast<int>(v) + r; y += 2)
    for (int x = static_cast<int>(u) - r; x <= static_cast<int>(u) + r; x += 2) {
      if (x < 0 || y < 0 || x >= frame.depth.width || y >= frame.depth.height) continue;
      const std::uint16_t mm =
          frame.depth.data[static_cast<std::size_t>(y) * frame.depth.width + x];
      if (mm == 0) continue;
      ++returns;
      nearer += mm < near_mm;
    }
  if (returns < 4) return Visibility::Unknown;
  return 2 * nearer > returns ? Visibility::Hidden : Visibility::Visible;
}

}  // namespace narrate::perception
