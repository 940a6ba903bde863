// Arm control: the torque and hold modes, the gripper, the limits commands are held to, and the
// kinematics a tracker asks for (link poses, Jacobians, gravity torques).

#include <cmath>

#include "narrate/core/error.hpp"
#include "world_impl.hpp"

namespace narrate::sim {
namespace {

// Gripper finger motor: fraction of the position error closed per step (then speed-limited).
constexpr double kFingerGain = 0.05;
// Hold motors: fraction of the posture error closed per step.
constexpr double kHoldGain = 0.02;

}  // namespace

using bullet::bt;

// ==== kinematics and control modes
// =================================================================

std::vector<double> World::Impl::gravity_torques(const Robot& r) const {
  const int n = static_cast<int>(r.links.size());
  std::vector<double> tau(r.arm_links.size(), 0.0);
  const Vec3 g = options.gravity;
  std::vector<Vec3> com(n);
  std::vector<Iso3> tf(n);
  for (int i = 0; i < n; ++i) {
    tf[i] = bullet_link_world(r, i);
    com[i] = tf[i].translation();
  }
  for (int i = 0; i < n; ++i) {
    const int k = r.links[i].arm_index;
    if (k < 0) continue;
    const Vec3 axis = tf[i].linear() * r.links[i].axis;
    const Vec3 pivot = com[i] - tf[i].linear() * r.links[i].pivot_to_com;
    double q = 0.0;
    for (int j = i; j < n; ++j) {
      // Is j in the subtree of i?
      int a = j;
      while (a > i) a = r.links[a].parent;
      if (a != i) continue;
      const Vec3 f = r.links[j].mass * g;
      q += r.links[i].prismatic ? f.dot(axis) : f.dot(axis.cross(com[j] - pivot));
    }
    tau[k] = -q;
  }
  return tau;
}

Eigen::MatrixXd World::Impl::jacobian(const Robot& r, int urdf_link) const {
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(6, static_cast<Eigen::Index>(r.arm_links.size()));
  const Vec3 p = link_world(r, urdf_link).translation();
  for (int i = r.frames[urdf_link].bullet_link; i >= 0; i = r.links[i].parent) {
    const int k = r.links[i].arm_index;
    if (k < 0) continue;
    const Iso3 tf = bullet_link_world(r, i);
    const Vec3 axis = tf.linear() * r.links[i].axis;
    const Vec3 pivot = tf.translation() - tf.linear() * r.links[i].pivot_to_com;
    if (r.links[i].prismatic) {
      J.block<3, 1>(0, k) = axis;
    } else {
      J.block<3, 1>(0, k) = axis.cross(p - pivot);
      J.block<3, 1>(3, k) = axis;
    }
  }
  return J;
}

void World::Impl::set_mode_hold(Robot& r) {
  if (r.mode == ControlMode::Hold) return;
  r.mode = ControlMode::Hold;
  r.hold_q = joint_positions(r);
  for (auto& m : r.hold_motors) world.addMultiBodyConstraint(m.get());
}

void World::Impl::set_mode_torque(Robot& r) {
  if (r.mode == ControlMode::Torque) return;
  r.mode = ControlMode::Torque;
  for (auto& m : r.hold_motors) world.removeMultiBodyConstraint(m.get());
}

void World::Impl::apply_commands(Robot& r) {
  const double dt = options.time_step;
  if (r.mode == ControlMode::Torque) {
    for (std::size_t k = 0; k < r.arm_links.size(); ++k) {
      const int l = r.arm_links[k];
      const double tau = r.command[k] - r.damping[k] * r.mb->getJointVel(l);
      r.applied[k] = tau;
      r.mb->addJointTorque(l, tau);
    }
  } else {
    const std::vector<double> g = gravity_torques(r);
    for (std::size_t k = 0; k < r.arm_links.size(); ++k) {
      const int l = r.arm_links[k];
      r.mb->addJointTorque(l, g[k]);
      r.applied[k] = g[k];
      btMultiBodyJointMotor& m = *r.hold_motors[k];
      m.setPositionTarget(r.hold_q[k], kHoldGain);
      m.setVelocityTarget(0.0, 1.0);
      m.setMaxAppliedImpulse(std::max(0.0, r.effort[k] - std::abs(g[k])) * dt);
    }
  }
  if (r.push_link >= 0)
    r.mb->addLinkForce(r.push_link, bt(r.push_force));
  else if (r.push_link == -1)
    r.mb->addBaseForce(bt(r.push_force));
  const double per_finger = r.finger_links.empty() ? 0.0
                                                   : std::clamp(r.gripper.width, 0.0, r.max_width) /
                                                         r.finger_links.size();
  for (auto& m : r.finger_motors) {
    m->setPositionTarget(per_finger, kFingerGain);
    m->setVelocityTarget(0.0, 1.0);
    m->setRhsClamp(r.spec.finger_speed);
    m->setMaxAppliedImpulse(r.gripper.max_force * dt);
  }
}

void World::Impl::read_back(Robot& r) {
  update_kinematics(r);
  double f = 0.0;
  for (auto& m : r.finger_motors) f = std::max(f, std::abs(m->getAppliedImpulse(0)));
  r.finger_force = f / options.time_step;
  if (r.mode == ControlMode::Hold)
    for (std::size_t k = 0; k < r.hold_motors.size(); ++k)
      r.applied[k] += r.hold_motors[k]->getAppliedImpulse(0) / options.time_step;
}

// ==== World: robots
// ================================================================================

std::vector<std::string> World::robot_names() const {
  std::vector<std::string> out;
  for (const auto& r : impl_->robots) out.push_back(r.name);
  return out;
}

const RobotSpec& World::robot_spec(const std::string& robot) const {
  return impl_->robot(robot).spec;
}

Pose World::base_pose(const std::string& robot) const { return impl_->robot(robot).base; }

std::vector<std::string> World::arm_joint_names(const std::string& robot) const {
  return impl_->robot(robot).arm_joint_names;
}

JointState World::joint_state(const std::string& robot) const {
  const auto& r = impl_->robot(robot);
  JointState s;
  for (std::size_t k = 0; k < r.arm_links.size(); ++k) {
    s.position.push_back(r.mb->getJointPos(r.arm_links[k]));
    s.velocity.push_back(r.mb->getJointVel(r.arm_links[k]));
    s.torque.push_back(r.applied[k]);
  }
  return s;
}

CommandStatus World::set_joint_torques(const std::string& robot, std::span<const double> torques) {
  auto& r = impl_->robot(robot);
  CommandStatus status;
  if (torques.size() != r.arm_links.size()) {
    status.accepted = false;
    status.message = "robot '" + robot + "': " + std::to_string(torques.size()) +
                     " torques given, the arm has " + std::to_string(r.arm_links.size()) +
                     " joints; arm held";
  } else {
    for (std::size_t k = 0; k < torques.size(); ++k) {
      if (!std::isfinite(torques[k])) {
        status.accepted = false;
        status.message = "robot '" + robot + "': torque for " + r.arm_joint_names[k] +
                         " is not finite; arm held";
        break;
      }
    }
  }
  if (!status.accepted) {
    impl_->set_mode_hold(r);
    return status;
  }
  for (std::size_t k = 0; k < torques.size(); ++k) {
    const double v = std::clamp(torques[k], -r.effort[k], r.effort[k]);
    if (v != torques[k]) {
      status.clamped = true;
      status.message = "clamped to the torque limits";
    }
    r.command[k] = v;
  }
  impl_->set_mode_torque(r);
  return status;
}

void World::hold(const std::string& robot) { impl_->set_mode_hold(impl_->robot(robot)); }

ControlMode World::control_mode(const std::string& robot) const { return impl_->robot(robot).mode; }

std::vector<double> World::gravity_torques(const std::string& robot) const {
  return impl_->gravity_torques(impl_->robot(robot));
}

void World::set_joint_positions(const std::string& robot, const std::vector<double>& q) {
  auto& r = impl_->robot(robot);
  if (q.size() != r.arm_links.size())
    throw InputError("robot '" + robot + "': " + std::to_string(q.size()) +
                     " joint positions given, the arm has " + std::to_string(r.arm_links.size()));
  for (std::size_t k = 0; k < q.size(); ++k) {
    if (!std::isfinite(q[k])) throw InputError("robot '" + robot + "': joint position not finite");
    r.mb->setJointPos(r.arm_links[k], std::clamp(q[k], r.lower[k], r.upper[k]));
    r.mb->setJointVel(r.arm_links[k], 0.0);
  }
  for (int l : r.finger_links) r.mb->setJointVel(l, 0.0);
  r.mb->updateCollisionObjectWorldTransforms(impl_->scratch_q, impl_->scratch_v);
  impl_->update_kinematics(r);
  if (r.mode == ControlMode::Hold) r.hold_q = impl_->joint_positions(r);
}

CommandStatus World::set_gripper(const std::string& robot, const GripperCommand& command) {
  auto& r = impl_->robot(robot);
  CommandStatus status;
  if (r.finger_links.empty()) {
    status.accepted = false;
    status.message = "robot '" + robot + "' has no gripper";
    return status;
  }
  if (!std::isfinite(command.width) || !std::isfinite(command.max_force) || command.width < 0.0 ||
      command.max_force < 0.0) {
    status.accepted = false;
    status.message = "robot '" + robot + "': gripper width and force must be finite and >= 0";
    return status;
  }
  GripperCommand c = command;
  if (c.width > r.max_width || c.max_force > r.spec.max_grasp_force) {
    status.clamped = true;
    status.message = "clamped to the gripper's stroke and force";
  }
  c.width = std::min(c.width, r.max_width);
  c.max_force = std::min(c.max_force, r.spec.max_grasp_force);
  r.gripper = c;
  return status;
}

GripperState World::gripper(const std::string& robot) const {
  const auto& r = impl_->robot(robot);
  GripperState s;
  s.present = !r.finger_links.empty();
  for (int l : r.finger_links) {
    s.width += r.mb->getJointPos(l);
    s.width_velocity += r.mb->getJointVel(l);
  }
  s.command = r.gripper;
  s.force = r.finger_force;
  s.max_width = r.max_width;
  return s;
}

void World::set_external_force(const std::string& robot, const std::string& link,
                               const Vec3& force) {
  auto& r = impl_->robot(robot);
  const int l = r.spec.description.link_index(link);
  if (l < 0) throw InputError("robot '" + robot + "' has no link '" + link + "'");
  if (!force.allFinite())
    throw InputError("external force on '" + robot + "/" + link + "' is not finite");
  r.push_force = force;
  r.push_link = force.isZero() ? -2 : r.frames[l].bullet_link;
}

Pose World::link_pose(const std::string& robot, const std::string& link) const {
  const auto& r = impl_->robot(robot);
  const int l = r.spec.description.link_index(link);
  if (l < 0) throw InputError("robot '" + robot + "' has no link '" + link + "'");
  return Pose::from(impl_->link_world(r, l));
}

Pose World::tcp_pose(const std::string& robot) const {
  const auto& r = impl_->robot(robot);
  return Pose::from(impl_->link_world(r, r.tcp_link));
}

Eigen::MatrixXd World::jacobian(const std::string& robot, const std::string& link) const {
  const auto& r = impl_->robot(robot);
  const int l = r.spec.description.link_index(link);
  if (l < 0) throw InputError("robot '" + robot + "' has no link '" + link + "'");
  return impl_->jacobian(r, l);
}

}  // namespace narrate::sim
