#pragma once
// The Cartesian impedance law written out as the textbook formula on the model's queries: M^-1
// by inverse(), Lambda from the eigen-decomposition, the null-space projector as a matrix, each
// query computing its own kinematics. The tests compare the tracker's torques with it; the
// benchmark times it as the baseline.

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "narrate/tracker/trajectory_tracker.hpp"

namespace narrate::tracker::testing {

/// Joint torques before the effort and rate limits, for the reference `ref` at (q, qd).
inline Eigen::VectorXd reference_torque(const RobotModel& model, const TrackerConfig& config,
                                        const CartesianReference& ref, const Eigen::VectorXd& q,
                                        const Eigen::VectorXd& qd) {
  const int n = model.dof();
  const Eigen::Isometry3d pose = model.forward(q);
  const Eigen::Matrix<double, 6, Eigen::Dynamic> J = model.jacobian(q);
  const Eigen::Matrix<double, 6, 1> twist = J * qd;

  Eigen::Matrix<double, 6, 1> wdot;
  Eigen::Vector3d pos_err = ref.position - pose.translation();
  if (pos_err.norm() > config.max_position_error)
    pos_err *= config.max_position_error / pos_err.norm();
  wdot.head<3>() =
      config.kp_position * pos_err + config.kd_position * (ref.velocity - twist.head<3>());
  const Eigen::AngleAxisd err(gripper_down(ref.yaw) * pose.linear().transpose());
  const Eigen::Vector3d rot_err = std::min(err.angle(), config.max_orientation_error) * err.axis();
  wdot.tail<3>() = config.kp_orientation * rot_err +
                   config.kd_orientation * (Eigen::Vector3d(0, 0, ref.yaw_rate) - twist.tail<3>());

  const Eigen::MatrixXd M = model.mass_matrix(q);
  const Eigen::MatrixXd Minv = M.inverse();
  const Eigen::VectorXd c = model.coriolis(q, qd);
  const Eigen::VectorXd g = model.gravity(q);
  const Eigen::Matrix<double, 6, 1> jdqd = model.jacobian_dot_qdot(q, qd);

  const Eigen::Matrix<double, 6, 6> lambda_inv = J * Minv * J.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> es(lambda_inv);
  const double floor = config.singular_value_floor;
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
  const Eigen::MatrixXd jbar = Minv * J.transpose() * lambda;
  const Eigen::MatrixXd null = Eigen::MatrixXd::Identity(n, n) - J.transpose() * jbar.transpose();
  const Eigen::VectorXd posture =
      M * (config.kp_posture * (config.rest_posture - q) - config.kd_posture * qd);
  tau += null * posture;

  for (int i = 0; i < n; ++i) {
    const JointLimits& lim = model.limits()[i];
    const double mii = M(i, i);
    const double below = lim.lower + config.joint_limit_margin - q[i];
    const double above = q[i] - (lim.upper - config.joint_limit_margin);
    if (below > 0.0) tau[i] += mii * config.joint_limit_gain * below;
    if (above > 0.0) tau[i] -= mii * config.joint_limit_gain * above;
    const double vmax = config.velocity_limit_fraction * lim.velocity;
    if (std::fabs(qd[i]) > vmax)
      tau[i] -= mii * 2.0 * config.kd_position * (qd[i] - std::copysign(vmax, qd[i]));
  }
  return tau;
}

/// Smallest eigenvalue of Lambda^-1 = J M^-1 J^T at q (1/kg or 1/(kg m^2)): below the
/// tracker's singular_value_floor the damped treatment applies.
inline double smallest_lambda_inverse_eigenvalue(const RobotModel& model,
                                                 const Eigen::VectorXd& q) {
  const Eigen::Matrix<double, 6, Eigen::Dynamic> J = model.jacobian(q);
  const Eigen::Matrix<double, 6, 6> lambda_inv = J * model.mass_matrix(q).inverse() * J.transpose();
  return Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>>(lambda_inv)
      .eigenvalues()
      .minCoeff();
}

}  // namespace narrate::tracker::testing
