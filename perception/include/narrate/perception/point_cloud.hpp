#pragma once
// Metric depth images to world-frame point clouds.

#include <Eigen/Core>
#include <span>
#include <vector>

#include "narrate/core/camera.hpp"

namespace narrate::perception {

/// A depth image: row-major metres along the optical axis; 0 or non-finite = no return.
struct DepthImage {
  int width = 0;
  int height = 0;
  std::vector<float> depth;
};

/// Bounds on valid returns (a real sensor's working range).
struct DepthRange {
  double min = 0.1;
  double max = 4.0;
};

/// World points of every valid pixel, subsampled by `stride` in both directions; `pixels`, when
/// given, receives each point's pixel index (v * width + u). Throws InputError when the image
/// does not match the camera.
std::vector<Eigen::Vector3d> depth_to_points(const DepthImage& image, const PinholeCamera& camera,
                                             DepthRange range = {}, int stride = 1,
                                             std::vector<std::size_t>* pixels = nullptr);

}  // namespace narrate::perception
