#pragma once
// The scene from camera frames: cubes from their ArUco markers (per-marker PnP, fused over faces
// and cameras with outlier rejection), objects without markers from depth (table plane,
// clusters, classification by colour and size, a fit of the object's shape), fixed fixtures
// from the cell description. Frames in, a SceneState-like estimate out; no transport, no clock.

#include <Eigen/Geometry>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "narrate/core/scene.hpp"
#include "narrate/perception/calibration.hpp"
#include "narrate/perception/camera_frame.hpp"
#include "narrate/perception/marker_map.hpp"
#include "narrate/perception/markers.hpp"

namespace narrate::perception {

/// How an object without markers is fitted: a rectangular block (sponge, steak) or a pan (a disc
/// with a rim wall and handles).
enum class ObjectShape { Block, Pan };

/// A named frame on an object (a handle to grasp), reported as `<object>_<name>` with the object.
struct ObjectFrameModel {
  std::string name;
  Eigen::Isometry3d object_from_frame = Eigen::Isometry3d::Identity();
  double size = 0.0;
};

/// What perception knows of an object without markers: its look and its shape. Lengths in m,
/// in the object's own frame (z up when it rests).
struct ObjectModel {
  std::string name;
  ObjectShape shape = ObjectShape::Block;
  std::vector<Eigen::Vector3d> colours;  ///< base colours of its surfaces, linear RGB in [0, 1]
  double length = 0.0;        ///< footprint along the object's x (a pan: handles included)
  double width = 0.0;         ///< footprint along the object's y
  double height = 0.0;        ///< top above the underside it rests on
  double frame_height = 0.0;  ///< the object frame above that underside
  Eigen::Vector2d frame_offset = Eigen::Vector2d::Zero();  ///< frame from the footprint's centre
  double rim_radius = 0.0;            ///< Pan: outer radius of the wall (the frame is on its axis)
  double rim_inner_radius = 0.0;      ///< Pan: inner radius of the wall
  std::vector<double> handle_angles;  ///< Pan: directions of the handles in the object frame, rad
  int symmetry = 2;                   ///< the shape repeats every 2 pi / symmetry of yaw (1: none)
  double size = 0.0;                  ///< characteristic size reported with the estimate
  std::vector<ObjectFrameModel> frames;
};

/// A fixed part of the cell taken from its description, not sensed (a sink, a stove): it is
/// listed in every estimate as such, and depth points inside `box` are not clustered.
struct Fixture {
  std::string name;
  Eigen::Isometry3d world_from_fixture = Eigen::Isometry3d::Identity();
  double size = 0.0;
  Eigen::AlignedBox3d box;  ///< world; empty: nothing to leave out of the clouds
  double top = 0.0;  ///< world z of its top, where an object may stand on it (a pan on a stove)
};

/// The cell as perception sees it: the marker map, the objects without markers, the fixtures,
/// and the world box in which objects lie (the table top and what stands on it).
struct CellDescription {
  MarkerMap markers;
  std::vector<ObjectModel> objects;
  std::vector<Fixture> fixtures;
  Eigen::AlignedBox3d workspace{Eigen::Vector3d(-1, -1, -0.05), Eigen::Vector3d(1, 1, 0.3)};
  double table_height = 0.0;  ///< the table top, world z, m
};

/// Tuning, with units. Defaults are the figures the README reports.
struct EstimatorOptions {
  int depth_stride = 3;              ///< use every n-th pixel of every n-th row
  double voxel_m = 0.005;            ///< voxel grid leaf
  double plane_threshold_m = 0.006;  ///< RANSAC inlier distance of the table plane
  double plane_max_tilt_deg = 10.0;  ///< the table plane's normal within this of world z
  double above_plane_m = 0.006;      ///< points this far above the plane may be objects
  double cluster_tolerance_m = 0.012;
  int min_cluster_points = 20;
  int min_fit_points = 60;  ///< fewer points of an object (a sliver in view) are not fitted
  /// A block's cluster whose footprint is shorter than this fraction of the model's along either
  /// axis is a partial view (in full view the footprint is at least 0.92 of it).
  double partial_extent = 0.85;
  double marker_inlier_px = 2.5;  ///< a marker whose RMS reprojection error under the fused
                                  ///< pose exceeds this is an outlier
  double max_marker_distance_m = 2.5;
  double table_check_m = 0.01;   ///< a camera that sees the table plane farther than this ...
  double table_check_deg = 2.0;  ///< ... or more tilted from where the cell says is suspect
  // The cube fit weighs each marker corner against the depth on the marker's face (which fixes
  // the distance a single small marker leaves uncertain) by their expected errors: a corner's,
  // and a RealSense-class depth error sigma(z) = base + quadratic * z^2, doubled because
  // neighbouring depth pixels are correlated.
  double corner_sigma_px = 0.3;
  double depth_sigma_base_m = 0.0005;
  double depth_sigma_quadratic = 0.0025;  ///< m per m^2
  int face_depth_samples = 5;             ///< a 5 x 5 grid over the marker's inner 60 %
  double upright_tilt_deg = 6.0;  ///< a cube fitted closer than this to upright is fitted upright
};

/// A marker of the map seen by one camera, with its pose and the object pose it implies.
struct MarkerObservation {
  std::string camera;
  MarkerCorners corners;
  MarkerEntry entry;
  MarkerPose pose;                           ///< in the camera's optical frame
  Eigen::Isometry3d world_from_object;       ///< the cube's pose this marker alone implies
  std::vector<Eigen::Vector3d> face_points;  ///< depth on the marker, camera frame, m
};

/// A depth cluster seen by one camera, with its class (empty: none) and fitted pose.
struct ClusterObservation {
  std::string camera;
  std::string object;                   ///< the class, or "" when it matches no model
  std::vector<Eigen::Vector3d> points;  ///< world, after the voxel grid
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< the object frame's position (fitted)
  double yaw = 0.0;
  bool yaw_observed = true;  ///< false when what shows the yaw was not seen (a pan's handles)
  Eigen::Vector3d extent = Eigen::Vector3d::Zero();  ///< along its principal axes and z
  double residual_m = 0.0;                           ///< RMS of the shape fit
  /// A block whose footprint is short of the model's (a hand over it, a pan's wall in front):
  /// the fit may slide along what is missing.
  bool partial = false;
};

/// Everything one camera frame gave.
struct FrameObservations {
  std::string camera;
  double stamp = 0.0;
  std::vector<MarkerCorners> detections;   ///< every marker found, mapped or not
  std::vector<MarkerObservation> markers;  ///< the mapped ones
  int unknown_markers = 0;                 ///< ids not in the map (ignored)
  std::vector<ClusterObservation> clusters;
  std::optional<Eigen::Vector4d> table_plane;  ///< n.x + d = 0, world, n up
  /// Not empty when the table plane this camera sees disagrees with the cell's table: the camera
  /// moved since its calibration, or the calibration is of another cell.
  std::string calibration_warning;
  double marker_ms = 0.0;  ///< wall time of detection and marker poses
  double depth_ms = 0.0;   ///< wall time of the point-cloud work
};

/// Where an estimate came from.
enum class EstimateSource { Markers, Depth, CellDescription };
std::string source_name(EstimateSource source);

/// One object of the estimate.
struct ObjectEstimate {
  std::string name;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< object frame, world, m
  double yaw = 0.0;          ///< rad, about world z, within (-pi / symmetry, pi / symmetry]
  int symmetry = 1;          ///< yaw is reported modulo 2 pi / symmetry (cubes: 4)
  bool yaw_observed = true;  ///< false: no view showed the yaw (a pan's handles hidden); yaw 0
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  double size = 0.0;
  std::vector<std::string> cameras;  ///< the cameras whose observations were used
  double confidence = 0.0;           ///< 0 .. 1
  double stamp = 0.0;                ///< time of the newest observation used, s
  EstimateSource source = EstimateSource::Markers;
  int used = 0;          ///< observations used (markers or clusters)
  int rejected = 0;      ///< observations rejected as outliers
  bool partial = false;  ///< every view used was partial (ClusterObservation::partial)
};

/// The scene at one time.
struct SceneEstimate {
  double stamp = 0.0;
  std::vector<ObjectEstimate> objects;
  int unknown_markers = 0;

  const ObjectEstimate* find(const std::string& name) const;
  /// The objects as the planner reads them (name, position, size, psi, orientation).
  SceneState to_scene_state() const;
};

/// Counters over the estimator's life.
struct EstimatorStats {
  long frames = 0;
  long rejected_frames = 0;
  long unknown_markers = 0;
  long calibration_warnings = 0;
  std::string last_rejection;
};

/// The perception core: calibrated cameras, per-frame observation, fusion.
class SceneEstimator {
 public:
  explicit SceneEstimator(CellDescription cell, EstimatorOptions options = {});
  ~SceneEstimator();
  SceneEstimator(SceneEstimator&&) noexcept;
  SceneEstimator& operator=(SceneEstimator&&) noexcept;

  /// Places a camera (its frames are read with these intrinsics and this pose).
  void add_camera(const CameraCalibration& calibration);
  std::vector<std::string> cameras() const;

  /// Markers and depth clusters of one frame. Throws InputError, naming the camera and field, for
  /// a frame that fails validation, an uncalibrated camera or intrinsics that differ from the
  /// calibration's (the frame is counted as rejected).
  FrameObservations observe(const CameraFrame& frame);
  /// The same for the frames of one instant, each camera's work on its own thread: the
  /// observations of the frames that pass validation, in their order; a frame that fails is
  /// counted (stats().rejected_frames, last_rejection) and left out, never thrown.
  /// `cluster_depth`, when given (one per frame, same camera and size), is the depth the
  /// clusters are made from instead of the frames' own: the frames with the robot filtered out,
  /// while the markers keep the depth of their faces next to the fingers.
  std::vector<FrameObservations> observe_all(const std::vector<CameraFrame>& frames,
                                             const std::vector<CameraFrame>& cluster_depth = {});
  /// The scene from the latest observations of each camera: cubes fused over markers and
  /// cameras, objects without markers over cameras, fixtures from the cell description.
  SceneEstimate fuse(const std::vector<FrameObservations>& observations) const;

  const CellDescription& cell() const;
  const EstimatorStats& stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Yaw difference wrapped to the symmetry: the smallest |a - b + k 2 pi / symmetry|, rad.
double yaw_error(double a, double b, int symmetry);
/// Yaw wrapped into (-pi / symmetry, pi / symmetry].
double wrap_yaw(double yaw, int symmetry);
/// The yaw about world z of a body that looks the same from every face (a cube whose six faces
/// carry the same marker), rad: of its x axis once the body axis nearest the vertical is taken
/// as z. A cube lying on a side face is as upright as one on its bottom; about its own z its yaw
/// would mean nothing.
double cube_yaw(const Eigen::Matrix3d& world_from_body);

/// An rgb8 picture of a frame with what perception saw drawn over it: marker outlines and ids,
/// depth clusters (tinted by class), the estimated object frames (x red, y green, z blue).
ColorImage draw_observations(const CameraFrame& frame, const CameraCalibration& calibration,
                             const FrameObservations& observations, const SceneEstimate& estimate);

}  // namespace narrate::perception
