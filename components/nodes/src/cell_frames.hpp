#pragma once
// The robot side's topics for ROS 2 viewers, as robot_state_publisher would make them from the
// same URDF: /joint_states named as the /robot_description URDF names its joints, every link's
// frame in its parent link on /tf and the arms' placements in the world on /tf_static, posed by
// forward kinematics of that URDF from the arms' measured state; and the objects' frames.
// Samples are made once and refilled in place on the ticks they go out.

#include <narrate_msgs/SensorPubSubTypes.h>
#include <narrate_msgs/VisualizationPubSubTypes.h>

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "narrate/dds/bus.hpp"
#include "narrate/episode/cell.hpp"
#include "narrate/sim/robot_description.hpp"

namespace narrate::nodes {

/// Physics ticks between the viewers' samples of the arms: 100 Hz of sim time (every 10th tick
/// at 1 kHz), at least every tick.
int frame_ticks(double control_period);

/// The cell's joints and link frames, from its composed URDF (cell_urdf()).
class CellFrames {
 public:
  /// `urdf`: the cell's URDF as cell_urdf(cell) composes it. Throws InputError for a URDF it
  /// cannot read.
  CellFrames(const std::string& urdf, const episode::CellDescription& cell);

  /// world -> each arm's root link (the composed URDF's fixed joints from its root), stamped 0.
  tf2_msgs::msg::TFMessage static_frames() const;
  /// A joint state sample: the moving joints the arms measure (controlled joints and fingers),
  /// by their URDF names, in the URDF's depth-first order; positions still zero.
  sensor_msgs::msg::JointState joint_state() const;
  /// Writes the arms' measured state at sim time t into `js` (from joint_state()): each arm
  /// joint's position, each finger at half its arm's opening (the opening is what a parallel
  /// gripper measures). Velocities and efforts stay empty: a finger's are not measured.
  void fill(double t, const std::vector<episode::ArmInput>& in,
            sensor_msgs::msg::JointState& js) const;
  /// A sample of every link's frame in its parent link but the arms' roots (on /tf_static).
  tf2_msgs::msg::TFMessage link_frames() const;
  /// Poses each link of `tf` (from link_frames()) at the positions of `js` (from fill()),
  /// stamped as it.
  void fill(const sensor_msgs::msg::JointState& js, tf2_msgs::msg::TFMessage& tf) const;
  /// Moving joints neither an arm's controlled joint nor a finger: not measured, so left out of
  /// /joint_states and posed at their zero.
  const std::vector<std::string>& unmeasured() const { return unmeasured_; }

 private:
  // Where a measured joint's position comes from.
  struct Source {
    std::size_t arm = 0;
    int joint = -1;  // index into the arm's q; -1: a finger
  };
  // A link posed on /tf: its parent joint, and the joint state slot of that joint (-1: fixed
  // or not measured).
  struct Posed {
    int joint = 0;
    int slot = -1;
  };
  void measure(const episode::CellDescription& cell, int joint);

  sim::RobotDescription d_;
  std::vector<Eigen::Isometry3d> origins_;  // per joint: its child in its parent at zero
  std::vector<std::string> names_;          // measured joints, slot order
  std::vector<Source> sources_;             // per slot
  std::vector<int> placed_;                 // joints placing an arm's root in the world
  std::vector<Posed> posed_;
  std::vector<std::string> unmeasured_;
};

/// The robot side's writers for viewers: /tf_static once, /joint_states and the arms' /tf every
/// frame_ticks(), the objects' /tf at MPC ticks. Nothing waits for a reader of them.
class FramePublisher {
 public:
  /// Latches /tf_static at once; the arms go out every `every` ticks.
  FramePublisher(dds::Bus& bus, const CellFrames& frames, int every);
  /// Tick k's arms, on the ticks they go out.
  void arms(unsigned long long k, double t, const std::vector<episode::ArmInput>& in);
  /// The objects' frames (ground truth, named after the objects).
  void objects(double t, const std::vector<ObjectState>& objects);

 private:
  const CellFrames& frames_;
  unsigned long long every_;
  dds::Writer<tf2_msgs::msg::TFMessage, tf2_msgs::msg::TFMessagePubSubType> static_, tf_;
  dds::Writer<sensor_msgs::msg::JointState, sensor_msgs::msg::JointStatePubSubType> joints_;
  sensor_msgs::msg::JointState js_;  // refilled on each tick that goes out
  tf2_msgs::msg::TFMessage links_;
};

}  // namespace narrate::nodes
