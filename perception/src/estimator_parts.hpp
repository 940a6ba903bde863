#pragma once
// The estimator's stages, private to the library: depth segmentation (PCL, clusters.cpp), the
// fits of objects without markers (object_fit.cpp) and the fusion of cube markers
// (cube_fusion.cpp).

#include <Eigen/Geometry>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "narrate/perception/scene_estimator.hpp"

namespace narrate::perception::detail {

/// A world point with its colour (linear RGB in [0, 1]) and its height above the table plane.
struct ColoredPoint {
  Eigen::Vector3d p;
  Eigen::Vector3f rgb;
  double height = 0.0;
};

/// What the depth of one frame holds above the table.
struct DepthSegments {
  std::optional<Eigen::Vector4d> plane;  ///< n.x + d = 0, n up
  std::vector<std::vector<ColoredPoint>> clusters;
};

/// Back-projects the frame's depth into the world, keeps the workspace, voxel grid, RANSAC table
/// plane, drops the plane and the fixtures' boxes, Euclidean clusters.
DepthSegments segment_depth(const CameraFrame& frame, const PinholeCamera& camera,
                            const CellDescription& cell, const EstimatorOptions& options);

/// The model a cluster is by colour and size; nothing when it matches none.
const ObjectModel* classify_cluster(const std::vector<ColoredPoint>& cluster,
                                    const std::vector<ObjectModel>& models);

/// Whether an unclassified cluster is a piece of a pan's cluster cut off from it: a handle the
/// missing depth along the rim's silhouette separated from the wall (its own size matches no
/// model). True when the piece has the pan's colours, stands no higher than the pan, lies within
/// `gap_m` of the body and within the pan's footprint of the body's centre.
bool is_pan_piece(const std::vector<ColoredPoint>& piece, const std::vector<ColoredPoint>& body,
                  const ObjectModel& pan, double gap_m);

/// The object frame of a cluster of a known model, seen by a camera at `eye` (world).
ClusterObservation fit_cluster(const std::vector<ColoredPoint>& cluster, const ObjectModel& model,
                               const std::string& camera, const Eigen::Vector3d& eye);

/// One object from its clusters in several cameras (outliers rejected).
std::optional<ObjectEstimate> fuse_clusters(const ObjectModel& model,
                                            const std::vector<const ClusterObservation*>& seen,
                                            const std::map<std::string, double>& stamps);

/// A placed camera.
struct CameraView {
  PinholeIntrinsics intrinsics;
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
};

/// A cube's pose from its markers in every camera: hypotheses from each marker's PnP poses,
/// the one most markers agree with, then a joint least-squares refinement of the reprojection
/// error over the agreeing markers of all cameras.
struct CubeFit {
  Eigen::Isometry3d world_from_object = Eigen::Isometry3d::Identity();
  int used = 0;
  int rejected = 0;
  double rms_px = 0.0;
  std::vector<std::string> cameras;
};
std::optional<CubeFit> fuse_cube(const std::vector<const MarkerObservation*>& seen,
                                 const std::map<std::string, CameraView>& views,
                                 const EstimatorOptions& options);

/// The object pose a marker's pose implies (the face "any" resolved to the most upright one).
Eigen::Isometry3d object_from_marker_observation(const MarkerEntry& entry,
                                                 const Eigen::Isometry3d& world_from_marker);

}  // namespace narrate::perception::detail
