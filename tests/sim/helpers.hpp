#pragma once
// Test-side motion helpers: a joint-space PD with gravity compensation, a damped least-squares IK
// on the robot description, and smooth joint moves. Scripted motions only, not the tracker.

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "narrate/sim/world.hpp"

namespace narrate::sim::testing {

/// tau = g(q) + Kp (q* - q) + Kd (qd* - qd).
struct JointPd {
  std::vector<double> kp, kd;

  static JointPd panda() {
    return {{600, 600, 600, 600, 250, 150, 50}, {50, 50, 50, 40, 15, 12, 5}};
  }
  static JointPd uniform(std::size_t n, double kp, double kd) {
    return {std::vector<double>(n, kp), std::vector<double>(n, kd)};
  }

  std::vector<double> torques(const World& w, const std::string& robot,
                              const std::vector<double>& q_des,
                              const std::vector<double>& qd_des = {}) const {
    const JointState s = w.joint_state(robot);
    std::vector<double> tau = w.gravity_torques(robot);
    for (std::size_t k = 0; k < tau.size(); ++k) {
      const double vd = qd_des.empty() ? 0.0 : qd_des[k];
      tau[k] += kp[k] * (q_des[k] - s.position[k]) + kd[k] * (vd - s.velocity[k]);
    }
    return tau;
  }
};

/// The arm joints' positions inside the description's movable-joint vector.
inline std::vector<double> full_q(const RobotSpec& spec, const std::vector<double>& arm_q,
                                  double finger = 0.04) {
  const auto& d = spec.description;
  std::vector<double> q;
  std::size_t k = 0;
  for (int j : d.movable_joints()) {
    const bool is_finger = std::find(spec.finger_joints.begin(), spec.finger_joints.end(),
                                     d.joints[j].name) != spec.finger_joints.end();
    q.push_back(is_finger ? finger : arm_q.at(k++));
  }
  return q;
}

/// TCP pose in the world for arm joints q (from the description, not the physics).
inline Pose tcp_at(const World& w, const std::string& robot, const std::vector<double>& q) {
  const RobotSpec& spec = w.robot_spec(robot);
  const int tcp = spec.description.link_index(spec.tcp_link);
  return w.base_pose(robot) * spec.description.link_pose(tcp, full_q(spec, q));
}

/// Damped least squares on position and orientation from one seed; nullopt when it does not
/// converge.
inline std::optional<std::vector<double>> solve_ik_from(const World& w, const std::string& robot,
                                                        const Pose& target, std::vector<double> q) {
  const RobotSpec& spec = w.robot_spec(robot);
  const auto& d = spec.description;
  std::vector<double> lo, hi;
  for (int j : d.movable_joints()) {
    if (std::find(spec.finger_joints.begin(), spec.finger_joints.end(), d.joints[j].name) !=
        spec.finger_joints.end())
      continue;
    lo.push_back(d.joints[j].limits.bounded ? d.joints[j].limits.lower : -10);
    hi.push_back(d.joints[j].limits.bounded ? d.joints[j].limits.upper : 10);
  }
  const std::size_t n = q.size();
  auto error = [&](const std::vector<double>& qq) {
    const Pose p = tcp_at(w, robot, qq);
    Eigen::Matrix<double, 6, 1> e;
    e.head<3>() = target.position - p.position;
    const Eigen::AngleAxisd aa(target.orientation * p.orientation.conjugate());
    e.tail<3>() = aa.axis() * aa.angle();
    return e;
  };
  for (int it = 0; it < 300; ++it) {
    const auto e = error(q);
    if (e.head<3>().norm() < 1e-5 && e.tail<3>().norm() < 1e-4) return q;
    Eigen::MatrixXd J(6, static_cast<Eigen::Index>(n));
    for (std::size_t k = 0; k < n; ++k) {
      auto qp = q;
      qp[k] += 1e-6;
      J.col(static_cast<Eigen::Index>(k)) = -(error(qp) - e) / 1e-6;
    }
    const Eigen::MatrixXd A = J * J.transpose() + 1e-4 * Eigen::MatrixXd::Identity(6, 6);
    const Eigen::VectorXd dq = J.transpose() * A.ldlt().solve(e);
    for (std::size_t k = 0; k < n; ++k)
      q[k] =
          std::clamp(q[k] + std::clamp(dq[static_cast<Eigen::Index>(k)], -0.2, 0.2), lo[k], hi[k]);
  }
  return std::nullopt;
}

/// IK from the given seed, then from seeds turned towards the target and with the wrist turned.
inline std::optional<std::vector<double>> solve_ik(const World& w, const std::string& robot,
                                                   const Pose& target,
                                                   const std::vector<double>& seed) {
  if (auto q = solve_ik_from(w, robot, target, seed)) return q;
  const Vec3 local = w.base_pose(robot).inverse() * target.position;
  for (double wrist : {0.0, 1.5, -1.5}) {
    std::vector<double> s = seed;
    s[0] = std::atan2(local.y(), local.x());
    s.back() += wrist;
    if (auto q = solve_ik_from(w, robot, target, s)) return q;
  }
  return std::nullopt;
}

/// Gripper pointing down (TCP z along world -z) with the fingers closing along the yaw direction
/// rotated by 90 degrees: yaw 0 closes the fingers along world y.
inline Quat down(double yaw) {
  return Quat(Eigen::AngleAxisd(yaw, Vec3::UnitZ())) * Quat(Eigen::AngleAxisd(M_PI, Vec3::UnitX()));
}

/// Moves the arm from where it is to q_goal along a minimum-jerk path, tracking it with the PD,
/// then settles for `settle` seconds. `each_step` runs after every physics step.
inline void move_joints(World& w, const std::string& robot, const std::vector<double>& q_goal,
                        double duration, const JointPd& pd, double settle = 0.2,
                        const std::function<void()>& each_step = {}) {
  const std::vector<double> q0 = w.joint_state(robot).position;
  const int steps = static_cast<int>(std::round(duration / w.time_step()));
  const int settle_steps = static_cast<int>(std::round(settle / w.time_step()));
  std::vector<double> qd(q0.size()), qv(q0.size());
  for (int i = 1; i <= steps + settle_steps; ++i) {
    const double s = std::min(1.0, static_cast<double>(i) / steps);
    const double b = 10 * s * s * s - 15 * s * s * s * s + 6 * s * s * s * s * s;
    const double db = (30 * s * s - 60 * s * s * s + 30 * s * s * s * s) / duration;
    for (std::size_t k = 0; k < q0.size(); ++k) {
      qd[k] = q0[k] + b * (q_goal[k] - q0[k]);
      qv[k] = i <= steps ? db * (q_goal[k] - q0[k]) : 0.0;
    }
    w.set_joint_torques(robot, pd.torques(w, robot, qd, qv));
    w.step();
    if (each_step) each_step();
  }
}

/// Moves several arms at once (each to its own joint goal) along minimum-jerk paths.
inline void move_arms(World& w,
                      const std::vector<std::pair<std::string, std::vector<double>>>& goals,
                      double duration, const JointPd& pd, double settle = 0.2,
                      const std::function<void()>& each_step = {}) {
  std::vector<std::vector<double>> q0;
  for (const auto& [robot, goal] : goals) q0.push_back(w.joint_state(robot).position);
  const int steps = static_cast<int>(std::round(duration / w.time_step()));
  const int settle_steps = static_cast<int>(std::round(settle / w.time_step()));
  for (int i = 1; i <= steps + settle_steps; ++i) {
    const double s = std::min(1.0, static_cast<double>(i) / steps);
    const double b = 10 * s * s * s - 15 * s * s * s * s + 6 * s * s * s * s * s;
    const double db = (30 * s * s - 60 * s * s * s + 30 * s * s * s * s) / duration;
    for (std::size_t r = 0; r < goals.size(); ++r) {
      const auto& goal = goals[r].second;
      std::vector<double> qd(goal.size()), qv(goal.size());
      for (std::size_t k = 0; k < goal.size(); ++k) {
        qd[k] = q0[r][k] + b * (goal[k] - q0[r][k]);
        qv[k] = i <= steps ? db * (goal[k] - q0[r][k]) : 0.0;
      }
      w.set_joint_torques(goals[r].first, pd.torques(w, goals[r].first, qd, qv));
    }
    w.step();
    if (each_step) each_step();
  }
}

/// Holds every listed arm at its current posture (PD) for `seconds`.
inline void hold_arms(World& w, const std::vector<std::string>& robots, double seconds,
                      const JointPd& pd, const std::function<void()>& each_step = {}) {
  std::vector<std::pair<std::string, std::vector<double>>> goals;
  for (const auto& r : robots) goals.emplace_back(r, w.joint_state(r).position);
  const int steps = static_cast<int>(std::round(seconds / w.time_step()));
  for (int i = 0; i < steps; ++i) {
    for (const auto& [r, q] : goals) w.set_joint_torques(r, pd.torques(w, r, q));
    w.step();
    if (each_step) each_step();
  }
}

/// IK to a TCP pose, then a smooth move there; fails the test when IK does not converge.
inline void move_tcp(World& w, const std::string& robot, const Pose& target, double duration,
                     const JointPd& pd, double settle = 0.2,
                     const std::function<void()>& each_step = {}) {
  const auto q = solve_ik(w, robot, target, w.joint_state(robot).position);
  ASSERT_TRUE(q.has_value()) << "no IK solution for " << target.position.transpose();
  move_joints(w, robot, *q, duration, pd, settle, each_step);
}

}  // namespace narrate::sim::testing
