#include "narrate/perception/visibility.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "narrate/core/error.hpp"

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

long remove_known_surface(CameraFrame& frame, const std::vector<float>& surface_m,
                          double tolerance_m, int grow_px) {
  const int w = frame.depth.width, h = frame.depth.height;
  if (!frame.has_depth()) return 0;
  if (surface_m.size() != frame.depth.data.size())
    throw InputError("camera '" + frame.camera + "': the robot's depth is " +
                     std::to_string(surface_m.size()) + " pixels, the frame's " +
                     std::to_string(frame.depth.data.size()));
  // The nearest known surface within grow_px of each pixel: rows, then columns, each known
  // pixel spread over its neighbours (the robot covers a small part of the image).
  const float none = std::numeric_limits<float>::infinity();
  std::vector<float> rows(surface_m.size(), none), nearest(surface_m.size(), none);
  const auto at = [w](int x, int y) { return static_cast<std::size_t>(y) * w + x; };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float s = surface_m[at(x, y)];
      if (!(s > 0.0f)) continue;
      for (int xx = std::max(0, x - grow_px); xx <= std::min(w - 1, x + grow_px); ++xx)
        rows[at(xx, y)] = std::min(rows[at(xx, y)], s);
    }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float s = rows[at(x, y)];
      if (s == none) continue;
      for (int yy = std::max(0, y - grow_px); yy <= std::min(h - 1, y + grow_px); ++yy)
        nearest[at(x, yy)] = std::min(nearest[at(x, yy)], s);
    }
  long removed = 0;
  for (std::size_t i = 0; i < frame.depth.data.size(); ++i) {
    std::uint16_t& mm = frame.depth.data[i];
    if (mm == 0 || nearest[i] == none) continue;
    if (mm >= (nearest[i] - tolerance_m) * 1000.0) mm = 0, ++removed;
  }
  return removed;
}

}  // namespace narrate::perception
