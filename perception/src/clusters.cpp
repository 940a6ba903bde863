// Depth to clusters with PCL: back-projection, workspace crop, voxel grid, RANSAC table plane,
// Euclidean clustering. The only file of the project that includes PCL (slow to compile).

#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/search/octree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <cmath>
#include <numbers>

#include "estimator_parts.hpp"
#include "narrate/perception/point_cloud.hpp"

namespace narrate::perception::detail {
namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZRGB>;

// The frame's depth in the world, inside the workspace, with each point's colour.
Cloud::Ptr back_project(const CameraFrame& frame, const PinholeCamera& camera,
                        const CellDescription& cell, int stride) {
  DepthImage metres;
  metres.width = frame.depth.width;
  metres.height = frame.depth.height;
  metres.depth.resize(frame.depth.data.size());
  for (std::size_t i = 0; i < metres.depth.size(); ++i)
    metres.depth[i] = 0.001f * static_cast<float>(frame.depth.data[i]);
  std::vector<std::size_t> pixels;
  const std::vector<Eigen::Vector3d> world = depth_to_points(metres, camera, {}, stride, &pixels);
  auto cloud = std::make_shared<Cloud>();
  cloud->reserve(world.size());
  const int step = frame.color.step > 0 ? frame.color.step : 3 * frame.color.width;
  const bool bgr = frame.color.encoding == "bgr8";
  for (std::size_t i = 0; i < world.size(); ++i) {
    if (!cell.workspace.contains(world[i])) continue;
    const std::size_t u = pixels[i] % frame.color.width, v = pixels[i] / frame.color.width;
    const std::uint8_t* c = &frame.color.data[v * step + 3 * u];
    pcl::PointXYZRGB p;
    p.x = static_cast<float>(world[i].x());
    p.y = static_cast<float>(world[i].y());
    p.z = static_cast<float>(world[i].z());
    p.r = bgr ? c[2] : c[0];
    p.g = c[1];
    p.b = bgr ? c[0] : c[2];
    cloud->push_back(p);
  }
  return cloud;
}

}  // namespace

DepthSegments segment_depth(const CameraFrame& frame, const PinholeCamera& camera,
                            const CellDescription& cell, const EstimatorOptions& o) {
  DepthSegments out;
  if (!frame.has_depth()) return out;
  const Cloud::Ptr raw = back_project(frame, camera, cell, std::max(1, o.depth_stride));
  if (raw->size() < 50) return out;
  auto cloud = std::make_shared<Cloud>();
  pcl::VoxelGrid<pcl::PointXYZRGB> voxel;
  voxel.setInputCloud(raw);
  const float leaf = static_cast<float>(o.voxel_m);
  voxel.setLeafSize(leaf, leaf, leaf);
  voxel.filter(*cloud);

  // The table: the largest plane whose normal is within plane_max_tilt_deg of world z.
  pcl::SACSegmentation<pcl::PointXYZRGB> sac;
  sac.setOptimizeCoefficients(true);
  sac.setModelType(pcl::SACMODEL_PERPENDICULAR_PLANE);
  sac.setAxis(Eigen::Vector3f::UnitZ());
  sac.setEpsAngle(static_cast<float>(o.plane_max_tilt_deg * std::numbers::pi / 180.0));
  sac.setMethodType(pcl::SAC_RANSAC);
  sac.setDistanceThreshold(o.plane_threshold_m);
  sac.setMaxIterations(200);
  sac.setInputCloud(cloud);
  pcl::PointIndices inliers;
  pcl::ModelCoefficients coefficients;
  sac.segment(inliers, coefficients);
  if (coefficients.values.size() != 4 || inliers.indices.size() < 100) return out;
  Eigen::Vector4d plane(coefficients.values[0], coefficients.values[1], coefficients.values[2],
                        coefficients.values[3]);
  plane /= plane.head<3>().norm();
  if (plane.z() < 0) plane = -plane;
  out.plane = plane;

  // Above the plane and outside every fixture: what may be objects.
  auto above = std::make_shared<Cloud>();
  std::vector<double> heights;
  for (const auto& p : cloud->points) {
    const Eigen::Vector3d x(p.x, p.y, p.z);
    const double h = plane.head<3>().dot(x) + plane.w();
    if (h < o.above_plane_m) continue;
    bool fixture = false;
    for (const Fixture& f : cell.fixtures)
      fixture = fixture || (!f.box.isEmpty() && f.box.contains(x));
    if (fixture) continue;
    above->push_back(p);
    heights.push_back(h);
  }
  if (above->size() < static_cast<std::size_t>(o.min_cluster_points)) return out;

  // An octree answers the clustering's radius searches about twice as fast as PCL's FLANN k-d
  // tree (whose unlimited radius search takes FLANN's sorted, set-based path).
  auto tree = std::make_shared<pcl::search::Octree<pcl::PointXYZRGB>>(o.cluster_tolerance_m);
  tree->setInputCloud(above);
  pcl::EuclideanClusterExtraction<pcl::PointXYZRGB> ec;
  ec.setClusterTolerance(o.cluster_tolerance_m);
  ec.setMinClusterSize(o.min_cluster_points);
  ec.setMaxClusterSize(static_cast<int>(above->size()));
  ec.setSearchMethod(tree);
  ec.setInputCloud(above);
  std::vector<pcl::PointIndices> clusters;
  ec.extract(clusters);
  for (const auto& c : clusters) {
    std::vector<ColoredPoint> points;
    points.reserve(c.indices.size());
    for (int i : c.indices) {
      const auto& p = above->points[static_cast<std::size_t>(i)];
      points.push_back({Eigen::Vector3d(p.x, p.y, p.z), Eigen::Vector3f(p.r, p.g, p.b) / 255.0f,
                        heights[static_cast<std::size_t>(i)]});
    }
    out.clusters.push_back(std::move(points));
  }
  return out;
}

}  // namespace narrate::perception::detail
