#include "cell_convert.hpp"

#include <string>

#include "convert.hpp"
#include "narrate/core/error.hpp"

namespace narrate::nodes {
namespace {

// The IDL's bounds: sequence<ArmDescription, 4>, sequence<JointDescription, 16>, ...
constexpr std::size_t kMaxArms = 4, kMaxJointsPerArm = 16, kMaxFingers = 4;

void check_bound(std::size_t n, std::size_t bound, const std::string& what) {
  if (n > bound)
    throw InputError("cell description: " + std::to_string(n) + " " + what + "; /robot/cell " +
                     "carries at most " + std::to_string(bound));
}

narrate_msgs::msg::JointDescription joint_msg(const episode::JointDescription& j) {
  narrate_msgs::msg::JointDescription m;
  m.name(j.name);
  m.lower(j.lower);
  m.upper(j.upper);
  m.velocity(j.velocity);
  m.effort(j.effort);
  return m;
}

narrate_msgs::msg::ArmDescription arm_msg(const episode::ArmDescription& a) {
  const std::string who = a.name.empty() ? "the arm" : "arm '" + a.name + "'";
  check_bound(a.joints.size(), kMaxJointsPerArm, "joints on " + who);
  check_bound(a.home.size(), kMaxJointsPerArm, "home values on " + who);
  check_bound(a.finger_joints.size(), kMaxFingers, "finger joints on " + who);
  narrate_msgs::msg::ArmDescription m;
  m.name(a.name);
  m.model(a.model);
  m.urdf(a.urdf);
  m.base_link(a.base_link);
  m.tool_link(a.tool_link);
  m.base().position(point_msg(a.base_position));
  m.base().orientation().x(a.base_orientation.x());
  m.base().orientation().y(a.base_orientation.y());
  m.base().orientation().z(a.base_orientation.z());
  m.base().orientation().w(a.base_orientation.w());
  for (const auto& j : a.joints) m.joints().push_back(joint_msg(j));
  m.home_positions(a.home);
  m.finger_joints(a.finger_joints);
  m.gripper_max_width(a.gripper_max_width);
  m.max_grasp_force(a.max_grasp_force);
  m.finger_speed(a.finger_speed);
  m.hand().centre(to_msg(a.hand.centre));
  m.hand().half_extents(to_msg(a.hand.half_extents));
  return m;
}

episode::ArmDescription arm_of(const narrate_msgs::msg::ArmDescription& m) {
  episode::ArmDescription a;
  a.name = m.name();
  a.model = m.model();
  a.urdf = m.urdf();
  a.base_link = m.base_link();
  a.tool_link = m.tool_link();
  a.base_position = from_msg(m.base().position());
  const geometry_msgs::msg::Quaternion& q = m.base().orientation();
  a.base_orientation = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z());
  for (const auto& j : m.joints())
    a.joints.push_back({j.name(), j.lower(), j.upper(), j.velocity(), j.effort()});
  a.home = m.home_positions();
  a.finger_joints = m.finger_joints();
  a.gripper_max_width = m.gripper_max_width();
  a.max_grasp_force = m.max_grasp_force();
  a.finger_speed = m.finger_speed();
  a.hand = {from_msg(m.hand().centre()), from_msg(m.hand().half_extents())};
  return a;
}

}  // namespace

narrate_msgs::msg::CellDescription to_msg(const episode::CellDescription& cell) {
  check_bound(cell.arms.size(), kMaxArms, "arms");
  narrate_msgs::msg::CellDescription m;
  m.source(cell.source);
  m.control_period(cell.control_period);
  m.lockstep(cell.lockstep);
  for (const auto& a : cell.arms) m.arms().push_back(arm_msg(a));
  return m;
}

episode::CellDescription from_msg(const narrate_msgs::msg::CellDescription& m) {
  episode::CellDescription cell;
  cell.source = m.source();
  cell.control_period = m.control_period();
  cell.lockstep = m.lockstep();
  for (const auto& a : m.arms()) cell.arms.push_back(arm_of(a));
  return cell;
}

}  // namespace narrate::nodes
