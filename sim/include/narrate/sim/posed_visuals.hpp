#pragma once
// A scene's visible shapes posed from what the simulator publishes, with no physics: the robots'
// links by forward kinematics of their joint positions, the objects at their poses. A camera
// participant renders these from /robot/state and /scene/ground_truth; the one-process run
// renders the same, so every composition sees the same pictures.

#include <string>
#include <vector>

#include "narrate/core/scene.hpp"
#include "narrate/sim/geometry.hpp"
#include "narrate/sim/scenes.hpp"

namespace narrate::sim {

/// One robot's measured posture: its arm joints (in World::arm_joint_names order) and its
/// finger opening (each finger at half of it).
struct RobotPosture {
  std::string robot;  ///< the scene's robot name ("panda", "left", "right")
  std::vector<double> arm_q;
  double gripper_width = 0.08;
};

/// The visible shapes of `scene` with its robots in `postures` (a robot left out stands at its
/// initial posture) and its objects at the poses in `objects` (by name; one left out stays at
/// its initial pose). Throws InputError for an unknown robot or a wrong number of joints.
std::vector<VisualShape> posed_visuals(const SceneSpec& scene,
                                       const std::vector<RobotPosture>& postures,
                                       const std::vector<ObjectState>& objects);

/// The robots' shapes alone, posed the same way (what a robot self-filter masks out of depth).
std::vector<VisualShape> posed_robot_visuals(const SceneSpec& scene,
                                             const std::vector<RobotPosture>& postures);

}  // namespace narrate::sim
