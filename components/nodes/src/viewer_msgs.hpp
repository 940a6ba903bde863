#pragma once
// What ROS 2 viewers (RViz, Foxglove) draw, as their standard messages: the frames of the
// scene's objects (tf2_msgs) and the markers (visualization_msgs) of the objects, the MPC's
// plan, the grippers and the keep-out spheres of the running formulation. Plain conversions;
// the participants that own the data write them, and no one waits for them.

#include <narrate_msgs/Visualization.h>

#include <Eigen/Geometry>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "narrate/core/scene.hpp"
#include "narrate/dialect/keep_out.hpp"
#include "narrate/mpc/trajectory_generator.hpp"

namespace narrate::nodes {

/// The frame viewer samples are given in: the root link of /robot_description.
inline constexpr const char* kWorldFrame = "world";

/// An isometry as a ROS transform.
geometry_msgs::msg::Transform to_transform(const Eigen::Isometry3d& t);
/// A ROS transform as an isometry (its quaternion normalised).
Eigen::Isometry3d from_transform(const geometry_msgs::msg::Transform& t);

/// The objects' frames in the world at sim time t, each named `prefix` + its name (a frame of an
/// object, "pan_handle", in the world too: its pose is a world pose).
tf2_msgs::msg::TFMessage object_frames(double t, const std::vector<ObjectState>& objects,
                                       const std::string& prefix = "");

/// How an arm is named in marker namespaces: its name, "arm" for the single arm.
std::string arm_label(const std::string& arm);

/// Each object's solid (ns "objects": a CYLINDER for a round one, else a CUBE of its box or its
/// size; its name in `text`) and its label (ns "labels", TEXT_VIEW_FACING), id its index.
std::vector<visualization_msgs::msg::Marker> object_markers(
    double t, const std::vector<ObjectState>& objects);
/// Each arm's planned positions x_1 .. x_N as a LINE_STRIP (ns "plan/<arm>", id 0).
std::vector<visualization_msgs::msg::Marker> plan_markers(double t,
                                                          const std::vector<mpc::ArmPlan>& plan);
/// A SPHERE at each gripper point of each arm (ns "gripper/<arm>", id the point's index; point
/// 0, {0, 0, 0}, is the tool centre point): the points the MPC keeps out of keep-out spheres.
std::vector<visualization_msgs::msg::Marker> gripper_markers(
    double t, const std::vector<ArmState>& arms, const std::vector<Eigen::Vector3d>& points);
/// A translucent SPHERE of each keep-out sphere (ns "keep_out", id its index, the constraint's
/// field in `text`).
std::vector<visualization_msgs::msg::Marker> keep_out_markers(
    double t, const std::vector<dialect::KeepOutSphere>& spheres);

/// One writer's markers over time: each update replaces the last, and the markers of the last
/// that this one lacks are deleted (by their ns and id, so another writer's markers on the
/// topic stay).
class MarkerUpdates {
 public:
  /// `markers` with a DELETE appended for each marker of the last update they lack.
  visualization_msgs::msg::MarkerArray next(std::vector<visualization_msgs::msg::Marker> markers);

 private:
  std::set<std::pair<std::string, int>> shown_;
};

}  // namespace narrate::nodes
