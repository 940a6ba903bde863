#include "narrate/episode/cell.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include "narrate/core/error.hpp"

namespace narrate::episode {
namespace {

// "arm 'left'" or "the arm" (a one-arm cell), for messages.
std::string arm_label(const ArmDescription& a) {
  return a.name.empty() ? "the arm" : "arm '" + a.name + "'";
}

// The description's joints against the chain the URDF gives: same names, same order, same limits.
void check_joints(const ArmDescription& a, const tracker::RobotModel& model) {
  const std::string who = arm_label(a);
  const auto& names = model.joint_names();
  const auto& limits = model.limits();
  for (std::size_t i = 0; i < a.joints.size(); ++i) {
    const JointDescription& j = a.joints[i];
    const auto at = std::find(names.begin(), names.end(), j.name);
    if (at == names.end())
      throw InputError(who + ": joint '" + j.name + "' is not a moving joint of the chain from '" +
                       a.base_link + "' to '" + a.tool_link + "' in its URDF");
    if (static_cast<std::size_t>(at - names.begin()) != i)
      throw InputError(who + ": joint '" + j.name + "' is listed at position " +
                       std::to_string(i + 1) + " but is joint " +
                       std::to_string(at - names.begin() + 1) + " of the chain, base to tool");
    const tracker::JointLimits& l = limits[i];
    if (j.lower != l.lower || j.upper != l.upper || j.velocity != l.velocity ||
        j.effort != l.effort)
      throw InputError(who + ": joint '" + j.name + "' limits differ from its URDF's");
  }
  if (a.joints.size() != names.size())
    throw InputError(who + ": lists " + std::to_string(a.joints.size()) +
                     " joints; the chain from '" + a.base_link + "' to '" + a.tool_link + "' has " +
                     std::to_string(names.size()) + " (first missing: '" + names[a.joints.size()] +
                     "')");
  if (a.home.size() != names.size())
    throw InputError(who + ": home posture has " + std::to_string(a.home.size()) + " values for " +
                     std::to_string(names.size()) + " joints");
  for (std::size_t i = 0; i < a.home.size(); ++i)
    if (!std::isfinite(a.home[i]))
      throw InputError(who + ": home posture of joint '" + names[i] + "' is not finite");
}

// The gripper and the tool box: finite and positive where they must be.
void check_gripper(const ArmDescription& a) {
  const std::string who = arm_label(a);
  if (!(a.gripper_max_width > 0.0) || !std::isfinite(a.gripper_max_width))
    throw InputError(who + ": gripper_max_width must be > 0 m");
  if (!(a.max_grasp_force > 0.0) || !std::isfinite(a.max_grasp_force))
    throw InputError(who + ": max_grasp_force must be > 0 N");
  if (!(a.finger_speed > 0.0) || !std::isfinite(a.finger_speed))
    throw InputError(who + ": finger_speed must be > 0 m/s");
  if (!a.hand.centre.allFinite() || !a.hand.half_extents.allFinite() ||
      (a.hand.half_extents.array() < 0.0).any())
    throw InputError(who + ": the hand box must be finite with half extents >= 0");
  if (!a.base_position.allFinite() || !a.base_orientation.coeffs().allFinite() ||
      !(a.base_orientation.norm() > 0.5))
    throw InputError(who + ": its base pose is not finite or its quaternion not a rotation");
}

ArmSetup arm_setup(const ArmDescription& a, double period) {
  tracker::ChainSpec chain;
  chain.base_link = a.base_link;
  chain.tip_link = a.tool_link;
  chain.world_to_base = a.world_from_base();
  ArmSetup s{
      a.name, tracker::RobotModel::from_urdf(a.urdf, chain, a.urdf_source()), {}, {}, a.hand};
  check_joints(a, s.model);
  check_gripper(a);
  s.tracker.rest_posture =
      Eigen::Map<const Eigen::VectorXd>(a.home.data(), static_cast<Eigen::Index>(a.home.size()));
  s.tracker.period = period;
  s.gripper.open_width = a.gripper_max_width;
  s.gripper.grasp_force = std::min(s.gripper.grasp_force, a.max_grasp_force);
  return s;
}

}  // namespace

Eigen::Isometry3d ArmDescription::world_from_base() const {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = base_orientation.normalized().toRotationMatrix();
  t.translation() = base_position;
  return t;
}

std::string ArmDescription::urdf_source() const {
  return name.empty() ? model + " URDF" : name + " arm's URDF";
}

std::vector<ArmSetup> arm_setups(const CellDescription& cell) {
  if (!(cell.control_period > 0.0) || !std::isfinite(cell.control_period))
    throw InputError("cell description from '" + cell.source + "': control_period must be > 0 s");
  if (cell.arms.empty()) throw InputError("cell description from '" + cell.source + "' has no arm");
  std::set<std::string> names;
  for (const ArmDescription& a : cell.arms)
    if (!names.insert(a.name).second)
      throw InputError("cell description from '" + cell.source + "': two arms are named '" +
                       a.name + "'");
  if (cell.arms.size() > 1 && names.count(""))
    throw InputError("cell description from '" + cell.source +
                     "': every arm of a two-arm cell needs a name");
  std::vector<ArmSetup> arms;
  for (const ArmDescription& a : cell.arms) arms.push_back(arm_setup(a, cell.control_period));
  return arms;
}

}  // namespace narrate::episode
