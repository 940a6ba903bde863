#include "narrate/sim/robot_visuals.hpp"

#include <algorithm>

#include "narrate/core/error.hpp"

namespace narrate::sim {

std::vector<double> movable_positions(const RobotDescription& d,
                                      const std::vector<std::string>& finger_joints,
                                      const std::vector<double>& arm_q, double gripper_width,
                                      const std::string& who) {
  std::vector<double> q;
  std::size_t next = 0;
  for (int j : d.movable_joints()) {
    if (std::find(finger_joints.begin(), finger_joints.end(), d.joints[j].name) !=
        finger_joints.end()) {
      q.push_back(gripper_width / 2.0);
    } else {
      if (next >= arm_q.size())
        throw InputError(who + ": " + std::to_string(arm_q.size()) +
                         " joint positions, but its arm has more joints");
      q.push_back(arm_q[next++]);
    }
  }
  if (next != arm_q.size())
    throw InputError(who + ": " + std::to_string(arm_q.size()) + " joint positions for " +
                     std::to_string(next) + " arm joints");
  return q;
}

std::vector<VisualShape> robot_visuals(const RobotDescription& d, const Pose& base,
                                       const std::vector<double>& movable_q) {
  std::vector<VisualShape> out;
  for (std::size_t l = 0; l < d.links.size(); ++l) {
    if (d.links[l].visuals.empty()) continue;
    const Pose link = base * d.link_pose(static_cast<int>(l), movable_q);
    for (const auto& v : d.links[l].visuals)
      out.push_back({v.shape, link * v.origin, v.appearance});
  }
  return out;
}

}  // namespace narrate::sim
