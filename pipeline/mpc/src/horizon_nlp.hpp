#pragma once
// Internal: the MPC's nonlinear program over the whole horizon, as an Ipopt TNLP.
// Decision variables are the states only, stage-major: z = [s_1, ..., s_N], s_k = per arm
// (x, y, z, psi). Inputs are implicit, u_k = (s_{k+1} - s_k) / dt, so the dynamics need no
// equality constraints and the velocity bounds are linear two-term rows. Stage k's OD functions
// are evaluated for all k at once (one tape lane per stage).

#include <IpTNLP.hpp>

#include <chrono>
#include <memory>
#include <vector>

#include "narrate/mpc/trajectory_generator.hpp"

namespace narrate::mpc {

class HorizonNlp : public Ipopt::TNLP {
 public:
  HorizonNlp(std::shared_ptr<const StageProgram> program, const MpcOptions& options);

  int num_variables() const { return n_; }
  int num_constraints() const { return m_; }
  int variable_index(int stage, int arm, int component) const {  // stage 1..N
    return (stage - 1) * 4 * arms_ + 4 * arm + component;
  }

  /// Writes the scene's parameters (objects, x0, t along the horizon) and the measured state.
  void set_scene(const SceneState& scene, const std::vector<std::string>& arm_names);
  /// The starting point of the next solve; multipliers are used when `warm`.
  void set_guess(std::vector<double> z, std::vector<double> z_l, std::vector<double> z_u,
                 std::vector<double> lambda, bool warm);
  void set_cold_guess();
  const std::vector<double>& measured() const { return measured_; }
  /// Wall-clock deadline of the next solve (Ipopt 3.11's max_cpu_time accumulates over
  /// ReOptimizeTNLP calls, so the limit is enforced here instead).
  void set_deadline(std::chrono::steady_clock::time_point deadline) {
    deadline_ = deadline;
    timed_out_ = false;
  }
  bool timed_out() const { return timed_out_; }
  /// The same deadline for another attempt at the same solve.
  void restart_deadline() { timed_out_ = false; }
  /// Full MPC cost (OD objective over the horizon + regularisation) at z; NaN if not finite.
  double objective_at(const std::vector<double>& z);

  // Results of the last solve.
  Ipopt::SolverReturn status() const { return status_; }
  const std::vector<double>& z() const { return z_; }
  const std::vector<double>& z_l() const { return z_l_; }
  const std::vector<double>& z_u() const { return z_u_; }
  const std::vector<double>& lambda() const { return lambda_; }
  double objective() const { return objective_; }
  int iterations() const { return iterations_; }
  double max_violation() const { return max_violation_; }
  /// The OD objective at stage 1 of the last evaluated point.
  double first_stage_objective();

  // Ipopt::TNLP
  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac, Ipopt::Index& nnz_h,
                    IndexStyleEnum& style) override;
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index m,
                       Ipopt::Number* g_l, Ipopt::Number* g_u) override;
  bool get_constraints_linearity(Ipopt::Index m, LinearityType* types) override;
  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z,
                          Ipopt::Number* z_l, Ipopt::Number* z_u, Ipopt::Index m, bool init_lambda,
                          Ipopt::Number* lambda) override;
  bool eval_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number& f) override;
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x,
                   Ipopt::Number* grad) override;
  bool eval_g(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Index m,
              Ipopt::Number* g) override;
  bool eval_jac_g(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Index m,
                  Ipopt::Index nele, Ipopt::Index* rows, Ipopt::Index* cols,
                  Ipopt::Number* values) override;
  bool eval_h(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number obj_factor,
              Ipopt::Index m, const Ipopt::Number* lambda, bool new_lambda, Ipopt::Index nele,
              Ipopt::Index* rows, Ipopt::Index* cols, Ipopt::Number* values) override;
  bool intermediate_callback(Ipopt::AlgorithmMode mode, Ipopt::Index iter, Ipopt::Number obj,
                             Ipopt::Number inf_pr, Ipopt::Number inf_du, Ipopt::Number mu,
                             Ipopt::Number d_norm, Ipopt::Number regularization_size,
                             Ipopt::Number alpha_du, Ipopt::Number alpha_pr, Ipopt::Index ls_trials,
                             const Ipopt::IpoptData* data,
                             Ipopt::IpoptCalculatedQuantities* cq) override;
  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n, const Ipopt::Number* x,
                         const Ipopt::Number* z_l, const Ipopt::Number* z_u, Ipopt::Index m,
                         const Ipopt::Number* g, const Ipopt::Number* lambda,
                         Ipopt::Number objective, const Ipopt::IpoptData* data,
                         Ipopt::IpoptCalculatedQuantities* cq) override;

 private:
  void load_state(symbolic::Evaluator& ev, const double* z);
  bool ensure_values(const double* z);
  bool ensure_first(const double* z);
  double regularisation(const double* z, double* grad) const;
  double previous_value(const double* z, int stage, int arm, int component) const;

  std::shared_ptr<const StageProgram> program_;
  MpcOptions options_;
  int horizon_, arms_, n_, m_, stage_rows_;
  std::vector<double> measured_;  // per arm (x, y, z, psi)
  symbolic::Evaluator values_ev_, first_ev_, second_ev_;
  unsigned long x_version_ = 0, values_version_ = ~0ul, first_version_ = ~0ul;
  bool values_finite_ = false, first_finite_ = false;

  // Structure: Jacobian triplets; for stage k and program entry e, the nnz index (or -1).
  std::vector<int> jac_rows_, jac_cols_;
  int stage_nnz_ = 0;                // stage entries come first, then the velocity rows
  std::vector<int> jac_stage_map_;   // N * E (function >= 1 entries; -1 for objective/dropped)
  std::vector<int> grad_stage_map_;  // N * E: variable index for objective entries, else -1
  std::vector<int> hess_rows_, hess_cols_;
  std::vector<int> hess_stage_map_;                    // N * H
  std::vector<std::pair<int, double>> hess_constant_;  // regularisation: (nnz, value)

  // Guess and results.
  std::vector<double> guess_z_, guess_zl_, guess_zu_, guess_lambda_;
  bool warm_ = false;
  std::vector<double> z_, z_l_, z_u_, lambda_, g_;
  double objective_ = 0.0, max_violation_ = 0.0;
  int iterations_ = 0;
  Ipopt::SolverReturn status_ = Ipopt::INTERNAL_ERROR;
  std::chrono::steady_clock::time_point deadline_ = std::chrono::steady_clock::time_point::max();
  bool timed_out_ = false;
};

}  // namespace narrate::mpc
