#pragma once
// The robot cell as its robot side describes itself (the simulator, a real driver, a mock):
// every arm's URDF, where it stands, its tool frame, controlled joints, gripper and control
// period. The planning, MPC and tracking participants build their arms from this and from
// nothing else, so a real robot that publishes it replaces the simulated one.

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "narrate/core/scene.hpp"
#include "narrate/episode/stages.hpp"

namespace narrate::episode {

/// One controlled joint: its name and its limits as the URDF states them.
struct JointDescription {
  std::string name;
  double lower = 0.0, upper = 0.0;  ///< rad (m for prismatic); +-1e9 for a continuous joint
  double velocity = 0.0;            ///< rad/s
  double effort = 0.0;              ///< N m
  bool operator==(const JointDescription&) const = default;
};

/// One arm of the cell.
struct ArmDescription {
  std::string name;       ///< "" for the single arm of a cell, "left" / "right" for two
  std::string model;      ///< which robot ("panda", "ur5e")
  std::string urdf;       ///< the arm's own URDF text, its own link and joint names
  std::string base_link;  ///< the chain's first link (the URDF's root for the whole arm)
  std::string tool_link;  ///< the tool centre point the arm is commanded at
  Vec3 base_position = Vec3::Zero();  ///< the base link in the world, m
  Eigen::Quaterniond base_orientation = Eigen::Quaterniond::Identity();
  std::vector<JointDescription> joints;    ///< controlled joints, base to tool
  std::vector<double> home;                ///< rest posture, one per controlled joint
  std::vector<std::string> finger_joints;  ///< a parallel gripper's prismatic joints
  double gripper_max_width = 0.08;         ///< m, fully open
  double max_grasp_force = 70.0;           ///< N per finger
  double finger_speed = 0.05;              ///< m/s per finger
  Box hand;                                ///< the hand's box in the tool frame

  /// The base pose: the normalized quaternion's rotation, then the position.
  Eigen::Isometry3d world_from_base() const;
  /// How messages about its URDF name it: "panda URDF" (one arm), "left arm's URDF".
  std::string urdf_source() const;
};

/// The whole cell.
struct CellDescription {
  std::string source;             ///< who describes it: "sim", "mock", a driver's name
  double control_period = 0.001;  ///< s between the robot's state samples and commands
  /// True: the robot waits for each tick's command (the simulator in lockstep); false: it runs
  /// on its own clock and applies the newest command that came (a real arm, --hardware).
  bool lockstep = true;
  std::vector<ArmDescription> arms;
};

/// The arms the loop drives, built from the description: each arm's model from its URDF text
/// (the one URDF validator, then the chain from base to tool link). Throws InputError naming
/// the arm and the element when the description is not usable: a URDF that fails to parse, a
/// joint listed that is not the chain's (or not in its order), limits that differ from the
/// URDF's, a home posture of the wrong size, a period that is not > 0, two arms of one name.
std::vector<ArmSetup> arm_setups(const CellDescription& cell);

}  // namespace narrate::episode
