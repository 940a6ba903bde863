#include "narrate/tracker/trajectory_tracker.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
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

namespace {

// Hold reasons of the tracker's own, as views so that holding formats nothing per tick.
constexpr std::string_view kInvalidState =
    "invalid joint state (size or non-finite value): holding";
constexpr std::string_view kNonFinite = "non-finite torque computed: holding";
// Room for every hold reason the tracker is given, so that taking one allocates nothing.
constexpr std::size_t kReasonCapacity = 256;

}  // namespace

TrajectoryTracker::TrajectoryTracker(RobotModel model, TrackerConfig config)
    : model_(std::move(model)), config_(std::move(config)), evaluator_(model_) {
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
  stale_reason_ = "stale plan: none newer than " + std::to_string(config_.stale_timeout) + " s";
  hold_reason_.reserve(kReasonCapacity);
  out_.reason.reserve(kReasonCapacity);
  rest_posture_ = config_.rest_posture;
  last_torque_ = JointVector::Zero(n);
  last_q_ = JointVector::Zero(n);
  tau_ = JointVector::Zero(n);
  out_.torque = Eigen::VectorXd::Zero(n);
}

std::string TrajectoryTracker::set_plan(ReferencePlan plan) {
  if (std::string why = plan.validate(); !why.empty()) return "plan rejected: " + why;
  plan_ = std::move(plan);
  holding_ = false;
  hold_reason_.clear();
  hold_pose_.reset();
  return {};
}

void TrajectoryTracker::hold(std::string_view reason) {
  if (!holding_) hold_pose_.reset();  // captured at the next update, at the current pose
  holding_ = true;
  hold_reason_.assign(reason);
}

void TrajectoryTracker::fallback_torque() {
  // Without a usable state the best estimate of "hold" is gravity at the last good pose.
  if (have_valid_state_)
    evaluator_.gravity(last_q_, tau_);
  else
    tau_.setZero(model_.dof());
}

void TrajectoryTracker::limit_torque() {
  const double step = config_.torque_rate_limit * config_.period;
  for (int i = 0; i < model_.dof(); ++i) {
    const double effort = model_.limits()[i].effort;
    double t = std::isfinite(tau_[i]) ? tau_[i] : last_torque_[i];
    t = std::clamp(t, -effort, effort);
    t = std::clamp(t, last_torque_[i] - step, last_torque_[i] + step);
    tau_[i] = t;
  }
  last_torque_ = tau_;
  out_.torque = tau_;
}

void TrajectoryTracker::task_acceleration(const CartesianReference& ref, const Vector6& twist,
                                          Vector6& wdot) const {
  // PD on position and on the rotation to "down with yaw psi".
  Eigen::Vector3d pos_err = ref.position - out_.position;
  if (pos_err.norm() > config_.max_position_error)
    pos_err *= config_.max_position_error / pos_err.norm();
  wdot.head<3>() =
      config_.kp_position * pos_err + config_.kd_position * (ref.velocity - twist.head<3>());
  const Eigen::AngleAxisd err(gripper_down(ref.yaw) * dynamics_.tcp.linear().transpose());
  const Eigen::Vector3d rot_err = std::min(err.angle(), config_.max_orientation_error) * err.axis();
  wdot.tail<3>() = config_.kp_orientation * rot_err +
                   config_.kd_orientation * (Eigen::Vector3d(0, 0, ref.yaw_rate) - twist.tail<3>());
}

void TrajectoryTracker::apply_lambda(const Eigen::Matrix<double, 6, 6>& lambda_inv,
                                     const Vector6& rhs, Vector6& out) const {
  // Lambda = (J M^-1 J^T)^-1, exact away from singularities; eigenvalues of Lambda^-1 below a
  // floor are damped so it stays bounded there (a direction that cannot be moved is not
  // pushed). Every eigenvalue is above the floor exactly when Lambda^-1 - floor I is positive
  // definite: then one Cholesky solve is the exact product; else the damped inverse from the
  // eigen-decomposition (both agree at the floor).
  using Matrix6 = Eigen::Matrix<double, 6, 6>;
  const double floor = config_.singular_value_floor;
  const Eigen::LLT<Matrix6> shifted(lambda_inv - floor * Matrix6::Identity());
  if (shifted.info() == Eigen::Success) {
    out = Eigen::LLT<Matrix6>(lambda_inv).solve(rhs);
    return;
  }
  const Eigen::SelfAdjointEigenSolver<Matrix6> es(lambda_inv);
  Vector6 inv;
  for (int i = 0; i < 6; ++i) {
    const double s = std::max(es.eigenvalues()[i], 0.0);
    const double damping2 = s < floor ? floor * floor - s * s : 0.0;
    inv[i] = s / (s * s + damping2);
  }
  out = es.eigenvectors() * (inv.asDiagonal() * (es.eigenvectors().transpose() * rhs));
}

bool TrajectoryTracker::impedance_torque(const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                                         const Vector6& wdot) {
  // tau = J^T Lambda (w* - Jdot qd) + C qd + g + N M a_posture with the dynamically consistent
  // null-space projector N = I - J^T Lambda J M^-1, which folds into one product with Lambda:
  // tau = J^T Lambda (w* - Jdot qd - J a_posture) + C qd + g + M a_posture.
  const TaskJacobian& J = dynamics_.jacobian;
  const Eigen::LLT<JointMatrix> mass(dynamics_.mass);
  if (mass.info() != Eigen::Success) return false;
  const Eigen::Matrix<double, 6, 6> lambda_inv = J * mass.solve(J.transpose());
  const JointVector posture = config_.kp_posture * (rest_posture_ - q) - config_.kd_posture * qd;
  const Vector6 rhs = wdot - dynamics_.jdot_qdot - J * posture;
  Vector6 force;
  apply_lambda(lambda_inv, rhs, force);
  tau_ = J.transpose() * force + dynamics_.bias + dynamics_.mass * posture;
  return true;
}

void TrajectoryTracker::joint_safety(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  // In full joint space: push back inside the limits, damp excess speed.
  for (int i = 0; i < model_.dof(); ++i) {
    const JointLimits& lim = model_.limits()[i];
    const double mii = dynamics_.mass(i, i);
    const double below = lim.lower + config_.joint_limit_margin - q[i];
    const double above = q[i] - (lim.upper - config_.joint_limit_margin);
    if (below > 0.0) tau_[i] += mii * config_.joint_limit_gain * below;
    if (above > 0.0) tau_[i] -= mii * config_.joint_limit_gain * above;
    const double vmax = config_.velocity_limit_fraction * lim.velocity;
    if (std::fabs(qd[i]) > vmax)
      tau_[i] -= mii * 2.0 * config_.kd_position * (qd[i] - std::copysign(vmax, qd[i]));
  }
}

const TrackerOutput& TrajectoryTracker::update(double t, const Eigen::VectorXd& q,
                                               const Eigen::VectorXd& qd) {
  const int n = model_.dof();
  if (q.size() != n || qd.size() != n || !q.allFinite() || !qd.allFinite() || !std::isfinite(t)) {
    hold(kInvalidState);
    out_.holding = true;
    out_.reason = hold_reason_;
    out_.position = out_.reference_position = Vec3::Zero();
    out_.yaw = out_.reference_yaw = 0.0;
    fallback_torque();
    limit_torque();
    return out_;
  }
  if (!have_valid_state_) evaluator_.gravity(q, last_torque_);  // no torque jump at start-up
  have_valid_state_ = true;
  last_q_ = q;

  evaluator_.evaluate(q, qd, dynamics_);
  const Vector6 twist = dynamics_.jacobian * qd;
  out_.position = dynamics_.tcp.translation();
  out_.yaw = gripper_yaw(dynamics_.tcp.linear());

  if (!holding_ && plan_ && t - plan_->t0 > config_.stale_timeout) hold(stale_reason_);
  CartesianReference ref;
  if (holding_) {
    if (!hold_pose_) {
      CartesianReference h;
      h.position = out_.position;
      h.yaw = out_.yaw;
      hold_pose_ = h;
    }
    ref = *hold_pose_;
  } else {
    ref = sample(*plan_, t);
  }
  out_.holding = holding_;
  if (out_.reason != hold_reason_) out_.reason = hold_reason_;  // only when it changes
  out_.reference_position = ref.position;
  out_.reference_yaw = ref.yaw;

  Vector6 wdot;
  task_acceleration(ref, twist, wdot);
  const bool solved = impedance_torque(q, qd, wdot);
  if (solved) joint_safety(q, qd);
  if (!solved || !tau_.allFinite()) {
    hold(kNonFinite);
    out_.holding = true;
    out_.reason = hold_reason_;
    fallback_torque();
  }
  limit_torque();
  return out_;
}

}  // namespace narrate::tracker
