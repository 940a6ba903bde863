#include "narrate/tracker/arm_plant.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <string>

#include "narrate/core/error.hpp"

namespace narrate::tracker {

ArmPlant::ArmPlant(const RobotModel& model, const Eigen::VectorXd& q0)
    : model_(model), evaluator_(model_), ldlt_(model.dof()) {
  const int n = model_.dof();
  if (q0.size() != n || !q0.allFinite())
    throw InputError("arm plant: a start posture of " + std::to_string(q0.size()) +
                     " finite values is needed for " + std::to_string(n) + " joints");
  q_ = q0;
  qd_ = JointVector::Zero(n);
  rhs_ = JointVector::Zero(n);
  for (int i = 0; i < n; ++i) {
    const JointLimits& l = model_.limits()[static_cast<std::size_t>(i)];
    q_(i) = std::clamp(q_(i), l.lower, l.upper);
  }
  evaluator_.evaluate(q_, qd_, dynamics_);  // kept for the state: one evaluation per step
}

void ArmPlant::step(const JointVector& tau, double dt) {
  ldlt_.compute(dynamics_.mass);
  rhs_ = tau - dynamics_.bias;
  qd_ += dt * ldlt_.solve(rhs_);
  q_ += dt * qd_;
  for (int i = 0; i < q_.size(); ++i) {
    const JointLimits& l = model_.limits()[static_cast<std::size_t>(i)];
    if (q_(i) < l.lower || q_(i) > l.upper) {
      q_(i) = std::clamp(q_(i), l.lower, l.upper);
      qd_(i) = 0.0;
    }
  }
  evaluator_.evaluate(q_, qd_, dynamics_);
}

void ArmPlant::holding_torque(const JointVector& held, JointVector& tau) {
  constexpr double kOmega = 20.0;  // rad/s
  rhs_ = kOmega * kOmega * (held - q_) - 2.0 * kOmega * qd_;
  tau = dynamics_.mass * rhs_ + dynamics_.bias;
}

}  // namespace narrate::tracker
