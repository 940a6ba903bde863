#pragma once
// A robot's visible shapes at a posture, from its description alone: what a camera sees of an
// arm, and what a robot self-filter masks out of depth. No physics and no scene: a perception
// process builds them from the URDF the robot publishes.

#include <string>
#include <vector>

#include "narrate/sim/geometry.hpp"
#include "narrate/sim/robot_description.hpp"

namespace narrate::sim {

/// Every movable joint's position (RobotDescription::movable_joints() order) of an arm whose
/// non-finger joints are at `arm_q` (in that order) and whose `finger_joints` are each at half
/// of `gripper_width`. Throws InputError naming `who` for a wrong number of arm joints.
std::vector<double> movable_positions(const RobotDescription& d,
                                      const std::vector<std::string>& finger_joints,
                                      const std::vector<double>& arm_q, double gripper_width,
                                      const std::string& who);

/// Each link's visuals posed by forward kinematics at `movable_q`, in the world frame of a robot
/// whose root stands at `base`.
std::vector<VisualShape> robot_visuals(const RobotDescription& d, const Pose& base,
                                       const std::vector<double>& movable_q);

}  // namespace narrate::sim
