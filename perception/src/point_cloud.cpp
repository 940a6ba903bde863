#include "narrate/perception/point_cloud.hpp"

#include <cmath>

#include "narrate/core/error.hpp"

namespace narrate::perception {

std::vector<Eigen::Vector3d> depth_to_points(const DepthImage& image, const PinholeCamera& camera,
                                             DepthRange range, int stride,
                                             std::vector<std::size_t>* pixels) {
  camera.intrinsics.validate(camera.name.empty() ? "camera" : camera.name);
  if (image.width != camera.intrinsics.width || image.height != camera.intrinsics.height)
    throw InputError("depth image is " + std::to_string(image.width) + "x" +
                     std::to_string(image.height) + " but camera '" + camera.name + "' is " +
                     std::to_string(camera.intrinsics.width) + "x" +
                     std::to_string(camera.intrinsics.height));
  if (image.depth.size() != static_cast<std::size_t>(image.width) * image.height)
    throw InputError("depth image has " + std::to_string(image.depth.size()) + " values for " +
                     std::to_string(image.width) + "x" + std::to_string(image.height) + " pixels");
  if (stride < 1) throw InputError("depth_to_points: stride must be >= 1");
  std::vector<Eigen::Vector3d> points;
  if (pixels) pixels->clear();
  for (int v = 0; v < image.height; v += stride)
    for (int u = 0; u < image.width; u += stride) {
      const std::size_t i = static_cast<std::size_t>(v) * image.width + u;
      const double d = image.depth[i];
      if (!std::isfinite(d) || d < range.min || d > range.max) continue;
      points.push_back(camera.unproject(u, v, d));
      if (pixels) pixels->push_back(i);
    }
  return points;
}

}  // namespace narrate::perception
