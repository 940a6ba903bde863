#include "horizon_nlp.hpp"

#include <IpIpoptData.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

namespace narrate::mpc {

using Ipopt::Index;
using Ipopt::Number;

HorizonNlp::HorizonNlp(std::shared_ptr<const StageProgram> program, const MpcOptions& options)
    : program_(std::move(program)),
      options_(options),
      horizon_(options.horizon),
      arms_(program_->num_arms()),
      values_ev_(program_->values(), static_cast<std::size_t>(options.horizon)),
      first_ev_(program_->first_order(), static_cast<std::size_t>(options.horizon)),
      second_ev_(program_->second_order(), static_cast<std::size_t>(options.horizon)) {
  const int ne = program_->num_equalities(), ni = program_->num_inequalities();
  stage_rows_ = ne + ni;
  n_ = horizon_ * 4 * arms_;
  m_ = horizon_ * stage_rows_ + n_;  // stage rows, then one velocity row per state component
  measured_.assign(static_cast<std::size_t>(4 * arms_), 0.0);

  const auto& vars = program_->variables();
  // Global index of local variable v at stage k (1-based), or -1 when it is the measured state.
  auto global = [&](int k, int v) {
    const LocalVariable& lv = vars[v];
    const int stage = lv.previous ? k - 1 : k;
    return stage < 1 ? -1 : variable_index(stage, lv.arm, lv.component);
  };

  // Jacobian: stage rows from the program, then the velocity rows (+1, -1).
  const auto& jac = program_->jacobian_entries();
  const int E = static_cast<int>(jac.size());
  jac_stage_map_.assign(static_cast<std::size_t>(horizon_ * E), -1);
  grad_stage_map_.assign(static_cast<std::size_t>(horizon_ * E), -1);
  for (int k = 1; k <= horizon_; ++k)
    for (int e = 0; e < E; ++e) {
      const int col = global(k, jac[e].variable);
      if (col < 0) continue;
      if (jac[e].function == 0) {
        grad_stage_map_[(k - 1) * E + e] = col;
        continue;
      }
      jac_stage_map_[(k - 1) * E + e] = static_cast<int>(jac_rows_.size());
      jac_rows_.push_back((k - 1) * stage_rows_ + jac[e].function - 1);
      jac_cols_.push_back(col);
    }
  stage_nnz_ = static_cast<int>(jac_rows_.size());
  for (int k = 1; k <= horizon_; ++k)
    for (int a = 0; a < arms_; ++a)
      for (int c = 0; c < 4; ++c) {
        const int row = horizon_ * stage_rows_ + variable_index(k, a, c);
        jac_rows_.push_back(row);
        jac_cols_.push_back(variable_index(k, a, c));
        if (k > 1) {
          jac_rows_.push_back(row);
          jac_cols_.push_back(variable_index(k - 1, a, c));
        }
      }

  // Hessian: deduplicated lower triangle of all stage blocks and the regularisation.
  std::map<std::pair<int, int>, int> slot;
  auto entry = [&](int r, int c) {
    if (r < c) std::swap(r, c);
    auto [it, inserted] = slot.emplace(std::make_pair(r, c), static_cast<int>(hess_rows_.size()));
    if (inserted) {
      hess_rows_.push_back(r);
      hess_cols_.push_back(c);
    }
    return it->second;
  };
  const auto& hess = program_->hessian_entries();
  const int H = static_cast<int>(hess.size());
  hess_stage_map_.assign(static_cast<std::size_t>(horizon_ * H), -1);
  for (int k = 1; k <= horizon_; ++k)
    for (int h = 0; h < H; ++h) {
      const int r = global(k, hess[h].row), c = global(k, hess[h].col);
      if (r < 0 || c < 0) continue;
      hess_stage_map_[(k - 1) * H + h] = entry(r, c);
    }
  const double dt2 = options_.dt * options_.dt;
  for (int k = 1; k <= horizon_; ++k)
    for (int a = 0; a < arms_; ++a)
      for (int c = 0; c < 4; ++c) {
        const double w = 2.0 * (c < 3 ? options_.velocity_weight : options_.yaw_rate_weight) / dt2;
        const int i = variable_index(k, a, c);
        hess_constant_.push_back({entry(i, i), w});
        if (k > 1) {
          const int j = variable_index(k - 1, a, c);
          hess_constant_.push_back({entry(j, j), w});
          hess_constant_.push_back({entry(i, j), -w});
        }
      }
  set_cold_guess();
}

void HorizonNlp::set_scene(const SceneState& scene, const std::vector<std::string>& arm_names) {
  std::vector<double> in(program_->layout().size());
  program_->layout().fill(scene, in);
  for (symbolic::Evaluator* ev : {&values_ev_, &first_ev_, &second_ev_}) {
    for (std::uint32_t i = 0; i < in.size(); ++i) std::fill_n(ev->input(i), horizon_, in[i]);
    double* t = ev->input(program_->time_input());
    for (int k = 0; k < horizon_; ++k) t[k] = scene.t + (k + 1) * options_.dt;
  }
  for (int a = 0; a < arms_; ++a) {
    const ArmState* arm = scene.arm(arm_names[a]);
    for (int c = 0; c < 3; ++c) measured_[4 * a + c] = arm->position[c];
    measured_[4 * a + 3] = arm->psi;
  }
  ++x_version_;  // parameters changed: cached evaluations are stale
}

void HorizonNlp::set_cold_guess() {
  guess_z_.assign(static_cast<std::size_t>(n_), 0.0);
  for (int k = 1; k <= horizon_; ++k)
    for (int i = 0; i < 4 * arms_; ++i) guess_z_[(k - 1) * 4 * arms_ + i] = measured_[i];
  guess_zl_.assign(static_cast<std::size_t>(n_), 0.0);
  guess_zu_.assign(static_cast<std::size_t>(n_), 0.0);
  guess_lambda_.assign(static_cast<std::size_t>(m_), 0.0);
  warm_ = false;
}

void HorizonNlp::set_guess(std::vector<double> z, std::vector<double> z_l, std::vector<double> z_u,
                           std::vector<double> lambda, bool warm) {
  guess_z_ = std::move(z);
  guess_zl_ = std::move(z_l);
  guess_zu_ = std::move(z_u);
  guess_lambda_ = std::move(lambda);
  warm_ = warm;
}

double HorizonNlp::previous_value(const double* z, int stage, int arm, int component) const {
  return stage <= 1 ? measured_[4 * arm + component] : z[variable_index(stage - 1, arm, component)];
}

void HorizonNlp::load_state(symbolic::Evaluator& ev, const double* z) {
  const auto& vars = program_->variables();
  for (int v = 0; v < static_cast<int>(vars.size()); ++v) {
    double* lanes = ev.input(program_->variable_input(v));
    const LocalVariable& lv = vars[v];
    for (int k = 1; k <= horizon_; ++k)
      lanes[k - 1] = lv.previous ? previous_value(z, k, lv.arm, lv.component)
                                 : z[variable_index(k, lv.arm, lv.component)];
  }
}

namespace {
bool all_finite(const symbolic::Evaluator& ev, std::uint32_t outputs, std::size_t lanes) {
  for (std::uint32_t k = 0; k < outputs; ++k) {
    const double* o = ev.output(k);
    for (std::size_t l = 0; l < lanes; ++l)
      if (!std::isfinite(o[l])) return false;
  }
  return true;
}
}  // namespace

bool HorizonNlp::ensure_values(const double* z) {
  if (values_version_ == x_version_) return values_finite_;
  if (first_version_ == x_version_) return first_finite_;  // first-order tape has the values too
  load_state(values_ev_, z);
  values_ev_.run();
  values_version_ = x_version_;
  values_finite_ = all_finite(values_ev_, values_ev_.tape().num_outputs(), horizon_);
  return values_finite_;
}

bool HorizonNlp::ensure_first(const double* z) {
  if (first_version_ == x_version_) return first_finite_;
  load_state(first_ev_, z);
  first_ev_.run();
  first_version_ = x_version_;
  first_finite_ = all_finite(first_ev_, first_ev_.tape().num_outputs(), horizon_);
  return first_finite_;
}

double HorizonNlp::regularisation(const double* z, double* grad) const {
  double r = 0.0;
  const double inv_dt2 = 1.0 / (options_.dt * options_.dt);
  for (int k = 1; k <= horizon_; ++k)
    for (int a = 0; a < arms_; ++a)
      for (int c = 0; c < 4; ++c) {
        const double w = (c < 3 ? options_.velocity_weight : options_.yaw_rate_weight) * inv_dt2;
        const int i = variable_index(k, a, c);
        const double d = z[i] - previous_value(z, k, a, c);
        r += w * d * d;
        if (grad) {
          grad[i] += 2.0 * w * d;
          if (k > 1) grad[variable_index(k - 1, a, c)] -= 2.0 * w * d;
        }
      }
  return r;
}

bool HorizonNlp::get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h,
                              IndexStyleEnum& style) {
  n = n_;
  m = m_;
  nnz_jac = static_cast<Index>(jac_rows_.size());
  nnz_h = static_cast<Index>(hess_rows_.size());
  style = C_STYLE;
  return true;
}

bool HorizonNlp::get_bounds_info(Index, Number* x_l, Number* x_u, Index, Number* g_l, Number* g_u) {
  for (int k = 1; k <= horizon_; ++k)
    for (int a = 0; a < arms_; ++a) {
      for (int c = 0; c < 3; ++c) {
        x_l[variable_index(k, a, c)] = options_.workspace_min[c];
        x_u[variable_index(k, a, c)] = options_.workspace_max[c];
      }
      x_l[variable_index(k, a, 3)] = -options_.yaw_limit;
      x_u[variable_index(k, a, 3)] = options_.yaw_limit;
    }
  const int ne = program_->num_equalities();
  for (int k = 0; k < horizon_; ++k)
    for (int i = 0; i < stage_rows_; ++i) {
      g_l[k * stage_rows_ + i] = i < ne ? 0.0 : -2e19;
      g_u[k * stage_rows_ + i] = 0.0;
    }
  for (int i = 0; i < n_; ++i) {
    const double step = ((i % 4) < 3 ? options_.max_speed : options_.max_yaw_rate) * options_.dt;
    g_l[horizon_ * stage_rows_ + i] = -step;
    g_u[horizon_ * stage_rows_ + i] = step;
  }
  return true;
}

bool HorizonNlp::get_constraints_linearity(Index m, LinearityType* types) {
  for (Index i = 0; i < m; ++i) types[i] = i < horizon_ * stage_rows_ ? NON_LINEAR : LINEAR;
  return true;
}

bool HorizonNlp::get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number* z_l,
                                    Number* z_u, Index m, bool init_lambda, Number* lambda) {
  if (init_x) std::copy_n(guess_z_.begin(), n, x);
  if (init_z) {
    std::copy_n(guess_zl_.begin(), n, z_l);
    std::copy_n(guess_zu_.begin(), n, z_u);
  }
  if (init_lambda) std::copy_n(guess_lambda_.begin(), m, lambda);
  return true;
}

bool HorizonNlp::eval_f(Index, const Number* x, bool new_x, Number& f) {
  if (new_x) ++x_version_;
  if (!ensure_values(x)) return false;
  const symbolic::Evaluator& ev = first_version_ == x_version_ ? first_ev_ : values_ev_;
  const double* c = ev.output(0);
  double sum = 0.0;
  for (int k = 0; k < horizon_; ++k) sum += c[k];
  f = sum + regularisation(x, nullptr);
  return std::isfinite(f);
}

bool HorizonNlp::eval_grad_f(Index n, const Number* x, bool new_x, Number* grad) {
  if (new_x) ++x_version_;
  if (!ensure_first(x)) return false;
  std::fill_n(grad, n, 0.0);
  const auto& jac = program_->jacobian_entries();
  const int E = static_cast<int>(jac.size());
  const std::uint32_t base = static_cast<std::uint32_t>(stage_rows_ + 1);
  for (int e = 0; e < E; ++e) {
    if (jac[e].function != 0) continue;
    const double* d = first_ev_.output(base + static_cast<std::uint32_t>(e));
    for (int k = 0; k < horizon_; ++k) {
      const int col = grad_stage_map_[k * E + e];
      if (col >= 0) grad[col] += d[k];
    }
  }
  regularisation(x, grad);
  return true;
}

bool HorizonNlp::eval_g(Index, const Number* x, bool new_x, Index, Number* g) {
  if (new_x) ++x_version_;
  if (!ensure_values(x)) return false;
  const symbolic::Evaluator& ev = first_version_ == x_version_ ? first_ev_ : values_ev_;
  for (int i = 0; i < stage_rows_; ++i) {
    const double* v = ev.output(static_cast<std::uint32_t>(i + 1));
    for (int k = 0; k < horizon_; ++k) g[k * stage_rows_ + i] = v[k];
  }
  for (int k = 1; k <= horizon_; ++k)
    for (int a = 0; a < arms_; ++a)
      for (int c = 0; c < 4; ++c) {
        const int i = variable_index(k, a, c);
        g[horizon_ * stage_rows_ + i] = x[i] - previous_value(x, k, a, c);
      }
  return true;
}

bool HorizonNlp::eval_jac_g(Index, const Number* x, bool new_x, Index, Index nele, Index* rows,
                            Index* cols, Number* values) {
  if (!values) {
    std::copy(jac_rows_.begin(), jac_rows_.end(), rows);
    std::copy(jac_cols_.begin(), jac_cols_.end(), cols);
    return true;
  }
  if (new_x) ++x_version_;
  if (!ensure_first(x)) return false;
  const auto& jac = program_->jacobian_entries();
  const int E = static_cast<int>(jac.size());
  const std::uint32_t base = static_cast<std::uint32_t>(stage_rows_ + 1);
  for (int e = 0; e < E; ++e) {
    if (jac[e].function == 0) continue;
    const double* d = first_ev_.output(base + static_cast<std::uint32_t>(e));
    for (int k = 0; k < horizon_; ++k) {
      const int idx = jac_stage_map_[k * E + e];
      if (idx >= 0) values[idx] = d[k];
    }
  }
  // Velocity rows: constant +1 / -1 after the stage entries.
  int idx = stage_nnz_;
  for (int k = 1; k <= horizon_; ++k)
    for (int a = 0; a < arms_; ++a)
      for (int c = 0; c < 4; ++c) {
        values[idx++] = 1.0;
        if (k > 1) values[idx++] = -1.0;
      }
  return idx == nele;
}

bool HorizonNlp::eval_h(Index, const Number* x, bool new_x, Number obj_factor, Index,
                        const Number* lambda, bool, Index nele, Index* rows, Index* cols,
                        Number* values) {
  if (!values) {
    std::copy(hess_rows_.begin(), hess_rows_.end(), rows);
    std::copy(hess_cols_.begin(), hess_cols_.end(), cols);
    return true;
  }
  if (new_x) ++x_version_;
  load_state(second_ev_, x);
  std::fill_n(second_ev_.input(program_->objective_factor_input()), horizon_, obj_factor);
  for (int i = 0; i < stage_rows_; ++i) {
    double* l = second_ev_.input(program_->multiplier_input(i));
    for (int k = 0; k < horizon_; ++k) l[k] = lambda[k * stage_rows_ + i];
  }
  second_ev_.run();
  std::fill_n(values, nele, 0.0);
  const int H = static_cast<int>(program_->hessian_entries().size());
  for (int h = 0; h < H; ++h) {
    const double* d = second_ev_.output(static_cast<std::uint32_t>(h));
    for (int k = 0; k < horizon_; ++k) {
      const int idx = hess_stage_map_[k * H + h];
      if (idx >= 0) values[idx] += d[k];
    }
  }
  for (const auto& [idx, w] : hess_constant_) values[idx] += obj_factor * w;
  for (Index i = 0; i < nele; ++i)
    if (!std::isfinite(values[i])) return false;
  return true;
}

void HorizonNlp::finalize_solution(Ipopt::SolverReturn status, Index n, const Number* x,
                                   const Number* z_l, const Number* z_u, Index m, const Number* g,
                                   const Number* lambda, Number objective,
                                   const Ipopt::IpoptData* data,
                                   Ipopt::IpoptCalculatedQuantities*) {
  status_ = status;
  z_.assign(x, x + n);
  z_l_.assign(z_l, z_l + n);
  z_u_.assign(z_u, z_u + n);
  lambda_.assign(lambda, lambda + m);
  g_.assign(g, g + m);
  objective_ = objective;
  iterations_ = data ? data->iter_count() : 0;
  // Largest violation of the returned point: stage rows, velocity rows and bounds.
  double v = 0.0;
  const int ne = program_->num_equalities();
  for (int k = 0; k < horizon_; ++k)
    for (int i = 0; i < stage_rows_; ++i) {
      const double gi = g[k * stage_rows_ + i];
      v = std::max(v, i < ne ? std::fabs(gi) : std::max(gi, 0.0));
    }
  for (int i = 0; i < n_; ++i) {
    const double step = ((i % 4) < 3 ? options_.max_speed : options_.max_yaw_rate) * options_.dt;
    v = std::max(v, std::fabs(g[horizon_ * stage_rows_ + i]) - step);
  }
  for (int i = 0; i < n_; ++i) {
    const int c = i % 4;
    const double lo = c < 3 ? options_.workspace_min[c] : -options_.yaw_limit;
    const double hi = c < 3 ? options_.workspace_max[c] : options_.yaw_limit;
    v = std::max({v, lo - x[i], x[i] - hi});
  }
  bool finite = std::isfinite(objective);
  for (Index i = 0; i < n; ++i) finite = finite && std::isfinite(x[i]);
  max_violation_ = finite ? v : std::numeric_limits<double>::infinity();
}

bool HorizonNlp::intermediate_callback(Ipopt::AlgorithmMode, Index, Number, Number, Number, Number,
                                       Number, Number, Number, Number, Index,
                                       const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) {
  if (std::chrono::steady_clock::now() > deadline_) {
    timed_out_ = true;
    return false;  // Ipopt stops with User_Requested_Stop and reports the current iterate
  }
  return true;
}

double HorizonNlp::objective_at(const std::vector<double>& z) {
  ++x_version_;
  Number f = 0.0;
  if (!eval_f(n_, z.data(), false, f)) return std::numeric_limits<double>::quiet_NaN();
  return f;
}

double HorizonNlp::first_stage_objective() {
  if (z_.empty()) return 0.0;
  ++x_version_;
  if (!ensure_values(z_.data())) return std::numeric_limits<double>::quiet_NaN();
  return values_ev_.output(0)[0];
}

}  // namespace narrate::mpc
