#include "narrate/tracker/trajectory_tracker.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>

namespace narrate::tracker {

Eigen::Matrix3d gripper_down(double yaw) {
  // Gripper axes in the world at yaw 0: x = x_w, y = -y_w (finger motion), z = -z_w
  // (approach) -- the Panda's hand in its usual "ready" posture.
  Eigen::Matrix3d down;
  down << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * down;
}

double gripper_yaw(const Eigen::Matrix3d& r) {
  // The gripper's x axis is (cos psi, sin psi, 0) for a gripper pointing down.
  return std::atan2(r(1, 0), r(0, 0));
}

TrajectoryTracker::TrajectoryTracker(RobotModel model, TrackerConfig config)
    : model_(std::move(model)), config_(std::move(config)) {
  const int n = model_.dof();
  if (config_.rest_posture.size() == 0) {
    config_.rest_posture.resize(n);
    for (int i = 0; i < n; ++i)
      config_.rest_posture[i] = 0.5 * (model_.limits()[i].lower + model_.limits()[i].upper);
  }
  if (config_.rest_posture.size() != n)
    throw std::invalid_argument("TrackerConfig::rest_posture has " +
                                std::to_string(config_.rest_posture.size()) + " values for " +
                                std::to_string(n) + " joints");
  if (!(config_.period > 0.0)) throw std::invalid_argument("TrackerConfig::period must be > 0");
  last_torque_ = Eigen::VectorXd::Zero(n);
}

std::string TrajectoryTracker::set_plan(ReferencePlan plan) {
  if (std::string why = plan.validate(); !why.empty()) return "plan rejected: " + why;
  plan_ = std::move(plan);
  holding_ = false;
  hold_reason_.clear();
  hold_pose_.reset();
  return {};
}

void TrajectoryTracker::hold(const std::string& reason) {
  if (!holding_) hold_pose_.reset();  // captured at the next update, at the current pose
  holding_ = true;
  hold_reason_ = reason;
}

Eigen::VectorXd TrajectoryTracker::fallback_torque() const {
  // Without a usable state the best estimate of "hold" is gravity at the last good pose.
  if (have_valid_state_) return model_.gravity(last_q_);
  return Eigen::VectorXd::Zero(model_.dof());
}

Eigen::VectorXd TrajectoryTracker::limit(Eigen::VectorXd tau) {
  const int n = model_.dof();
  const double step = config_.torque_rate_limit * config_.period;
  for (int i = 0; i < n; ++i) {
    const double effort = model_.limits()[i].effort;
    double t = std::isfinite(tau[i]) ? tau[i] : last_torque_[i];
    t = std::clamp(t, -effort, effort);
    t = std::clamp(t, last_torque_[i] - step, last_torque_[i] + step);
    tau[i] = t;
  }
  last_torque_ = tau;
  return tau;
}

TrackerOutput TrajectoryTracker::update(double t, const Eigen::VectorXd& q,
                                        const Eigen::VectorXd& qd) {
  const int n = model_.dof();
  TrackerOutput out;
  if (q.size() != n || qd.size() != n || !q.allFinite() || !qd.allFinite() || !std::isfinite(t)) {
    out.holding = true;
    out.reason = "invalid joint state (size or non-finite value): holding";
    hold(out.reason);
    out.torque = limit(fallback_torque());
    return out;
  }
  if (!have_valid_state_) last_torque_ = model_.gravity(q);  // no torque jump at start-up
  have_valid_state_ = true;
  last_q_ = q;

  const Eigen::Isometry3d pose = model_.forward(q);
  const Eigen::Matrix<double, 6, Eigen::Dynamic> J = model_.jacobian(q);
  const Eigen::Matrix<double, 6, 1> twist = J * qd;
  out.position = pose.translation();
  out.yaw = gripper_yaw(pose.linear());

  if (!holding_ && plan_ && t - plan_->t0 > config_.stale_timeout)
    hold("stale plan: none newer than " + std::to_string(config_.stale_timeout) + " s");
  CartesianReference ref;
  if (holding_) {
    if (!hold_pose_) {
      CartesianReference h;
      h.position = out.position;
      h.yaw = out.yaw;
      hold_pose_ = h;
    }
    ref = *hold_pose_;
    out.holding = true;
    out.reason = hold_reason_;
  } else {
    ref = sample(*plan_, t);
  }
  out.reference_position = ref.position;
  out.reference_yaw = ref.yaw;

  // Desired task acceleration: PD on position and on the rotation to "down with yaw psi".
  Eigen::Matrix<double, 6, 1> wdot;
  Eigen::Vector3d pos_err = ref.position - out.position;
  if (pos_err.norm() > config_.max_position_error)
    pos_err *= config_.max_position_error / pos_err.norm();
  wdot.head<3>() = config_.kp_position * pos_err +
                   config_.kd_position * (ref.velocity - twist.head<3>());
  const Eigen::AngleAxisd err(gripper_down(ref.yaw) * pose.linear().transpose());
  const Eigen::Vector3d rot_err = std::min(err.angle(), config_.max_orientation_error) * err.axis();
  wdot.tail<3>() = config_.kp_orientation * rot_err +
                   config_.kd_orientation * (Eigen::Vector3d(0, 0, ref.yaw_rate) - twist.tail<3>());

  const Eigen::MatrixXd M = model_.mass_matrix(q);
  const Eigen::MatrixXd Minv = M.inverse();
  const Eigen::VectorXd c = model_.coriolis(q, qd);
  const Eigen::VectorXd g = model_.gravity(q);
  const Eigen::Matrix<double, 6, 1> jdqd = model_.jacobian_dot_qdot(q, qd);

  // Lambda = (J M^-1 J^T)^-1, exact away from singularities; eigenvalues below a floor are
  // damped so it stays bounded there (a direction that cannot be moved is not pushed). Exact
  // elsewhere matters: the null-space projector below is built from it, and an approximate
  // one would leak the posture torque into the task.
  const Eigen::Matrix<double, 6, 6> lambda_inv = J * Minv * J.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> es(lambda_inv);
  const double floor = config_.singular_value_floor;
  Eigen::Matrix<double, 6, 1> inv;
  for (int i = 0; i < 6; ++i) {
    const double s = std::max(es.eigenvalues()[i], 0.0);
    const double damping2 = s < floor ? floor * floor - s * s : 0.0;
    inv[i] = s / (s * s + damping2);
  }
  const Eigen::Matrix<double, 6, 6> lambda =
      es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose();

  const Eigen::Matrix<double, 6, 1> force = lambda * (wdot - jdqd);
  Eigen::VectorXd tau = J.transpose() * force + c + g;

  // Posture in the dynamically consistent null space: N = I - J^T Jbar^T, Jbar = M^-1 J^T Lambda.
  const Eigen::MatrixXd jbar = Minv * J.transpose() * lambda;
  const Eigen::MatrixXd null = Eigen::MatrixXd::Identity(n, n) - J.transpose() * jbar.transpose();
  const Eigen::VectorXd posture =
      M * (config_.kp_posture * (config_.rest_posture - q) - config_.kd_posture * qd);
  tau += null * posture;

  // Joint safety in full joint space: push back inside the limits, damp excess speed.
  for (int i = 0; i < n; ++i) {
    const JointLimits& lim = model_.limits()[i];
    const double mii = M(i, i);
    const double below = lim.lower + config_.joint_limit_margin - q[i];
    const double above = q[i] - (lim.upper - config_.joint_limit_margin);
    if (below > 0.0) tau[i] += mii * config_.joint_limit_gain * below;
    if (above > 0.0) tau[i] -= mii * config_.joint_limit_gain * above;
    const double vmax = config_.velocity_limit_fraction * lim.velocity;
    if (std::fabs(qd[i]) > vmax)
      tau[i] -= mii * 2.0 * config_.kd_position * (qd[i] - std::copysign(vmax, qd[i]));
  }
  if (!tau.allFinite()) {
    out.holding = true;
    out.reason = "non-finite torque computed: holding";
    hold(out.reason);
    tau = fallback_torque();
  }
  out.torque = limit(tau);
  return out;
}

}  // namespace narrate::tracker
