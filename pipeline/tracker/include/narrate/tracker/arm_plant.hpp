#pragma once
// An arm's rigid-body motion under joint torques, from its model (KDL from its URDF) and nothing
// else: no contacts, no objects. The mock robot's arms move by it, as ros2_control's mock
// hardware stands in for a real one.

#include "narrate/tracker/robot_model.hpp"

namespace narrate::tracker {

/// One arm integrated by semi-implicit Euler: qdd = M(q)^-1 (tau - C(q, qd) qd - g(q)). A joint
/// that reaches a limit stops there. A step allocates nothing.
class ArmPlant {
 public:
  /// Starts at rest at `q0` (clamped to the limits). Throws InputError for a posture of the
  /// wrong size or not finite.
  ArmPlant(const RobotModel& model, const Eigen::VectorXd& q0);

  /// One step of `dt` s under `tau` (N m, size dof(); the caller has checked it is finite).
  void step(const JointVector& tau, double dt);
  /// The torques that hold the arm at `held`: gravity, and a joint-space spring and damper
  /// scaled by M(q) (critically damped, 20 rad/s on every joint, whatever its inertia).
  void holding_torque(const JointVector& held, JointVector& tau);

  const JointVector& q() const { return q_; }
  /// The tool centre point's world pose at q().
  const Eigen::Isometry3d& tcp() const { return dynamics_.tcp; }
  const JointVector& qd() const { return qd_; }
  int dof() const { return model_.dof(); }
  const RobotModel& model() const { return model_; }

 private:
  RobotModel model_;
  RobotModel::Evaluator evaluator_;
  ArmDynamics dynamics_;
  Eigen::LDLT<JointMatrix> ldlt_;
  JointVector q_, qd_, rhs_;
};

}  // namespace narrate::tracker
