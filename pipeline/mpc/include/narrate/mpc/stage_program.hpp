#pragma once
// One formulation compiled for the MPC: the OD functions of one horizon stage, with velocity
// substituted by finite differences and collision-style inequalities expanded to gripper
// points, as three tapes (values; values + Jacobian; Lagrangian Hessian) that evaluate every
// stage of the horizon in one pass.

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "narrate/dialect/formulation.hpp"
#include "narrate/symbolic/tape.hpp"

namespace narrate::mpc {

/// What the stage functions are built from.
struct StageOptions {
  double dt = 0.05;
  /// Points on the gripper in its own frame (z up, fingers open along y at psi = 0) where
  /// collision-style inequalities are evaluated; {0,0,0} is the tool centre point itself.
  std::vector<Eigen::Vector3d> gripper_points = {
      {0.0, 0.0, 0.0}, {0.0, 0.04, 0.0}, {0.0, -0.04, 0.0}};
  /// Drop every OD constraint (the paper's NARRATE† ablation).
  bool objective_only = false;
};

/// A decision variable of one stage: arm index, component (0..2 position, 3 yaw), and
/// whether it is the previous stage's (for velocities).
struct LocalVariable {
  int arm;
  int component;
  bool previous;
};

/// Where a scalar stage constraint comes from.
struct ConstraintOrigin {
  std::string field;       ///< "inequality_constraints[1]"
  int element = 0;         ///< element of a vector-valued constraint
  int gripper_point = -1;  ///< index into gripper_points (-1: not expanded)
};

/// The compiled stage functions of one formulation.
class StageProgram {
 public:
  StageProgram(const dialect::Formulation& formulation, const std::vector<std::string>& arms,
               const StageOptions& options);

  int num_arms() const { return static_cast<int>(arms_.size()); }
  int num_equalities() const { return static_cast<int>(eq_origin_.size()); }
  int num_inequalities() const { return static_cast<int>(ineq_origin_.size()); }
  const std::vector<ConstraintOrigin>& equality_origins() const { return eq_origin_; }
  const std::vector<ConstraintOrigin>& inequality_origins() const { return ineq_origin_; }
  const std::vector<LocalVariable>& variables() const { return vars_; }
  const dialect::InputLayout& layout() const { return layout_; }

  /// Inputs: the formulation's layout, then previous positions, then the multipliers.
  std::uint32_t num_inputs() const { return num_inputs_; }
  std::uint32_t variable_input(int local) const { return var_inputs_[local]; }
  std::uint32_t objective_factor_input() const { return sigma_input_; }
  std::uint32_t multiplier_input(int constraint) const { return lambda_input_ + constraint; }
  std::uint32_t time_input() const { return time_input_; }

  /// Outputs: [objective, equalities..., inequalities...].
  const std::shared_ptr<const symbolic::Tape>& values() const { return values_; }
  /// Outputs: the values above, then d function / d local variable for each jacobian_entries().
  const std::shared_ptr<const symbolic::Tape>& first_order() const { return first_; }
  /// Outputs: lower-triangular entries of the stage Lagrangian's Hessian (hessian_entries()).
  const std::shared_ptr<const symbolic::Tape>& second_order() const { return second_; }

  /// function: 0 objective, 1 + i equality i, 1 + m + j inequality j.
  struct JacobianEntry {
    int function;
    int variable;
  };
  struct HessianEntry {
    int row, col;  ///< local variables, row >= col
  };
  const std::vector<JacobianEntry>& jacobian_entries() const { return jac_; }
  const std::vector<HessianEntry>& hessian_entries() const { return hess_; }

 private:
  std::vector<std::string> arms_;
  dialect::InputLayout layout_;
  std::vector<LocalVariable> vars_;
  std::vector<std::uint32_t> var_inputs_;
  std::vector<ConstraintOrigin> eq_origin_, ineq_origin_;
  std::vector<JacobianEntry> jac_;
  std::vector<HessianEntry> hess_;
  std::uint32_t num_inputs_ = 0, sigma_input_ = 0, lambda_input_ = 0, time_input_ = 0;
  std::shared_ptr<const symbolic::Tape> values_, first_, second_;
};

}  // namespace narrate::mpc
