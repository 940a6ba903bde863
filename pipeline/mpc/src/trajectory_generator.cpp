#include "narrate/mpc/trajectory_generator.hpp"

#include <spdlog/spdlog.h>
#include <IpIpoptApplication.hpp>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <stdexcept>

#include "horizon_nlp.hpp"
#include "narrate/kkt/ipopt_ma27.hpp"

namespace narrate::mpc {

const char* to_string(SolveStatus s) {
  switch (s) {
    case SolveStatus::Optimal:
      return "optimal";
    case SolveStatus::Acceptable:
      return "acceptable";
    case SolveStatus::MaxIterations:
      return "max_iterations";
    case SolveStatus::Infeasible:
      return "infeasible";
    case SolveStatus::Failed:
      return "failed";
  }
  return "failed";
}

namespace {

// Sets an Ipopt option given as text; numbers are detected. False: unknown or out of range.
bool set_option(Ipopt::OptionsList& opt, const std::string& name, const std::string& value) {
  char* end = nullptr;
  const long as_int = std::strtol(value.c_str(), &end, 10);
  if (!value.empty() && *end == '\0')
    return opt.SetIntegerValue(name, static_cast<Ipopt::Index>(as_int)) ||
           opt.SetNumericValue(name, static_cast<double>(as_int));
  const double as_double = std::strtod(value.c_str(), &end);
  return (!value.empty() && *end == '\0') ? opt.SetNumericValue(name, as_double)
                                          : opt.SetStringValue(name, value);
}

bool user_sets(const MpcOptions& o, const std::string& name) {
  for (const auto& [n, v] : o.solver_options)
    if (n == name) return true;
  return false;
}

// One Ipopt instance with the MPC's settings (README "Trajectory Generator").
Ipopt::SmartPtr<Ipopt::IpoptApplication> make_solver(const MpcOptions& o,
                                                     const std::string& linear_solver) {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  auto opt = app->Options();
  opt->SetIntegerValue("print_level", o.solver_print_level);
  if (o.solver_print_level > 0) opt->SetStringValue("print_timing_statistics", "yes");
  opt->SetStringValue("sb", "yes");
  opt->SetStringValue("hessian_approximation", "exact");
  if (linear_solver == "ldl") {
    kkt::install_ipopt_ma27();
    opt->SetStringValue("linear_solver", "ma27");
  } else if (linear_solver == "mumps") {
    opt->SetStringValue("linear_solver", "mumps");
    // MUMPS over-allocates its workspace tenfold by default; on problems this small the
    // fresh pages cost more than the factorization itself.
    opt->SetIntegerValue("mumps_mem_percent", 5);
  } else {
    throw std::invalid_argument("unknown MPC linear solver \"" + linear_solver + "\" (ldl, mumps)");
  }
  opt->SetNumericValue("tol", o.tolerance);
  opt->SetNumericValue("constr_viol_tol", o.constraint_tolerance);
  opt->SetNumericValue("acceptable_tol", 1e-4);
  opt->SetIntegerValue("acceptable_iter", 5);
  opt->SetIntegerValue("max_iter", o.max_iterations);
  // No max_cpu_time: in Ipopt 3.11 it counts from the first solve, not from each
  // ReOptimizeTNLP; the per-solve wall-clock limit is HorizonNlp's deadline.
  // A monotone barrier with mu_init per solve (MpcOptions: small when warm, where the shifted
  // multipliers are nearly optimal). The adaptive strategy's quality-function oracle costs
  // extra solves and a search over mu every iteration, more than the iterations it saves.
  // The barrier subproblem counts as solved at 100 mu (Ipopt: 10 mu), so mu falls sooner.
  opt->SetStringValue("mu_strategy", "monotone");
  opt->SetNumericValue("barrier_tol_factor", 100.0);
  // The LDL^T of a quasi-definite KKT matrix is accurate: no residuals or refinement.
  opt->SetStringValue("fast_step_computation", "yes");
  opt->SetNumericValue("warm_start_bound_push", 1e-9);
  opt->SetNumericValue("warm_start_slack_bound_push", 1e-9);
  opt->SetNumericValue("warm_start_mult_bound_push", 1e-9);
  for (const auto& [name, value] : o.solver_options)
    if (!set_option(*opt, name, value))
      throw std::invalid_argument("Ipopt option " + name + " = " + value +
                                  " is unknown or out of range");
  // Initialize("") : never read an ipopt.opt lying in the working directory.
  if (app->Initialize("") != Ipopt::Solve_Succeeded)
    throw std::runtime_error("Ipopt failed to initialize");
  return app;
}

SolveStatus status_of(Ipopt::ApplicationReturnStatus rs, bool timed_out) {
  switch (rs) {
    case Ipopt::Solve_Succeeded:
      return SolveStatus::Optimal;
    case Ipopt::Solved_To_Acceptable_Level:
      return SolveStatus::Acceptable;
    case Ipopt::Maximum_Iterations_Exceeded:
    case Ipopt::Maximum_CpuTime_Exceeded:
      return SolveStatus::MaxIterations;
    case Ipopt::User_Requested_Stop:
      return timed_out ? SolveStatus::MaxIterations : SolveStatus::Failed;
    case Ipopt::Infeasible_Problem_Detected:
    case Ipopt::Restoration_Failed:
    case Ipopt::Not_Enough_Degrees_Of_Freedom:
      return SolveStatus::Infeasible;
    default:
      return SolveStatus::Failed;
  }
}

// Shifts the stage-major part [begin, end) of v (`blocks` stages) one stage forward; the last
// stage repeats.
std::vector<double> shift_stages(const std::vector<double>& v, std::size_t begin, std::size_t end,
                                 int blocks) {
  const int block = static_cast<int>(end - begin) / blocks;
  std::vector<double> out(end - begin);
  for (int k = 0; k < blocks; ++k) {
    const int from = std::min(k + 1, blocks - 1);
    std::copy_n(v.begin() + begin + from * block, block, out.begin() + k * block);
  }
  return out;
}

}  // namespace

// An Ipopt instance and whether it has set up the current NLP (ReOptimizeTNLP needs that).
struct Solver {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
  bool optimized_once = false;
};

struct TrajectoryGenerator::Impl {
  MpcOptions options;
  std::vector<std::string> arms;
  std::shared_ptr<const StageProgram> program;
  Ipopt::SmartPtr<HorizonNlp> nlp;
  Solver primary;
  Solver fallback;             // MUMPS, made when the project's KKT solver first fails
  bool have_previous = false;  // a usable previous solution to warm start from
  double previous_objective = 0.0;
  MpcStats stats;

  explicit Impl(MpcOptions o) : options(std::move(o)) {
    if (options.horizon < 1 || options.horizon > 200)
      throw std::invalid_argument("MPC horizon must be in 1..200");
    if (!(options.dt > 0.0)) throw std::invalid_argument("MPC dt must be > 0");
    primary.app = make_solver(options, options.linear_solver);
  }

  void warm_start_guess();
  Ipopt::ApplicationReturnStatus run(Solver& s, bool warm, std::string& message);
  Ipopt::ApplicationReturnStatus run_with_fallback(bool warm, MpcSolution& sol);
  bool attempt(bool warm, MpcSolution& sol, double& objective);
  void fill_plan(MpcSolution& sol) const;
};

TrajectoryGenerator::TrajectoryGenerator(MpcOptions options)
    : impl_(std::make_unique<Impl>(std::move(options))) {}
TrajectoryGenerator::~TrajectoryGenerator() = default;
TrajectoryGenerator::TrajectoryGenerator(TrajectoryGenerator&&) noexcept = default;
TrajectoryGenerator& TrajectoryGenerator::operator=(TrajectoryGenerator&&) noexcept = default;

const MpcOptions& TrajectoryGenerator::options() const { return impl_->options; }
const MpcStats& TrajectoryGenerator::stats() const { return impl_->stats; }
bool TrajectoryGenerator::has_formulation() const { return impl_->program != nullptr; }
const StageProgram& TrajectoryGenerator::program() const {
  if (!impl_->program) throw std::logic_error("TrajectoryGenerator: no formulation set");
  return *impl_->program;
}

void TrajectoryGenerator::set_formulation(const dialect::Formulation& formulation,
                                          const std::vector<std::string>& arms) {
  if (arms.empty()) throw std::invalid_argument("TrajectoryGenerator: no arms");
  StageOptions so;
  so.dt = impl_->options.dt;
  so.gripper_points = impl_->options.gripper_points;
  so.objective_only = impl_->options.objective_only;
  impl_->arms = arms;
  impl_->program = std::make_shared<StageProgram>(formulation, arms, so);
  impl_->nlp = new HorizonNlp(impl_->program, impl_->options);
  impl_->primary.optimized_once = false;
  impl_->fallback.optimized_once = false;
  impl_->have_previous = false;
}

void TrajectoryGenerator::reset_warm_start() { impl_->have_previous = false; }

std::vector<ArmPlan> hold_plan(const SceneState& scene, const std::vector<std::string>& arms,
                               int horizon) {
  std::vector<ArmPlan> plan;
  for (const auto& name : arms) {
    const ArmState* arm = scene.arm(name);
    ArmPlan p;
    p.arm = name;
    const Vec3 x = arm ? arm->position : Vec3::Zero();
    const double psi = arm ? arm->psi : 0.0;
    p.positions.assign(static_cast<std::size_t>(horizon), x);
    p.yaws.assign(static_cast<std::size_t>(horizon), psi);
    p.velocities.assign(static_cast<std::size_t>(horizon), Vec3::Zero());
    p.yaw_rates.assign(static_cast<std::size_t>(horizon), 0.0);
    plan.push_back(std::move(p));
  }
  return plan;
}

void step_point_mass(SceneState& scene, const std::vector<ArmPlan>& plan, double dt) {
  for (const auto& p : plan) {
    ArmState* arm = scene.arm(p.arm);
    if (!arm || p.velocities.empty()) continue;
    arm->position += p.velocities[0] * dt;
    arm->psi += p.yaw_rates[0] * dt;
    arm->velocity = p.velocities[0];
  }
  scene.t += dt;
}

// The previous solution shifted one stage forward, primal and dual.
void TrajectoryGenerator::Impl::warm_start_guess() {
  HorizonNlp& p = *nlp;
  const int N = options.horizon;
  const std::size_t stage_rows = static_cast<std::size_t>(p.num_constraints() - p.num_variables());
  const auto& lambda = p.lambda();
  // Multipliers: the OD rows of every stage, then the velocity rows (one per state component).
  std::vector<double> shifted = shift_stages(lambda, 0, stage_rows, N);
  const auto velocity = shift_stages(lambda, stage_rows, lambda.size(), N);
  shifted.insert(shifted.end(), velocity.begin(), velocity.end());
  p.set_guess(shift_stages(p.z(), 0, p.z().size(), N), shift_stages(p.z_l(), 0, p.z_l().size(), N),
              shift_stages(p.z_u(), 0, p.z_u().size(), N), std::move(shifted), true);
}

Ipopt::ApplicationReturnStatus TrajectoryGenerator::Impl::run(Solver& s, bool warm,
                                                              std::string& message) {
  auto opt = s.app->Options();
  opt->SetStringValue("warm_start_init_point", warm ? "yes" : "no");
  // Same NLP object, same structure: the linear solver keeps its analysis (and the project's
  // LDL^T its order) from the previous solve.
  opt->SetStringValue("warm_start_same_structure", s.optimized_once ? "yes" : "no");
  if (!user_sets(options, "mu_init"))
    opt->SetNumericValue("mu_init", warm ? options.warm_mu_init : options.cold_mu_init);
  Ipopt::ApplicationReturnStatus rs;
  try {
    rs = s.optimized_once ? s.app->ReOptimizeTNLP(nlp) : s.app->OptimizeTNLP(nlp);
  } catch (const Ipopt::IpoptException& e) {
    rs = Ipopt::Unrecoverable_Exception;
    message = "solver exception: " + e.Message();
  } catch (const std::exception& e) {
    rs = Ipopt::NonIpopt_Exception_Thrown;
    message = std::string("solver exception: ") + e.what();
  }
  s.optimized_once =
      s.optimized_once || (rs != Ipopt::Invalid_Option && rs != Ipopt::Invalid_Problem_Definition &&
                           rs != Ipopt::Unrecoverable_Exception &&
                           rs != Ipopt::NonIpopt_Exception_Thrown && rs != Ipopt::Internal_Error);
  return rs;
}

// Runs the primary solver; when the project's KKT solver reported an error Ipopt cannot recover
// from, the same solve (same guess, same deadline) is retried with MUMPS.
Ipopt::ApplicationReturnStatus TrajectoryGenerator::Impl::run_with_fallback(bool warm,
                                                                            MpcSolution& sol) {
  const std::uint64_t errors = kkt::unrecoverable_errors();
  Ipopt::ApplicationReturnStatus rs = run(primary, warm, sol.message);
  if (options.linear_solver != "ldl" || kkt::unrecoverable_errors() == errors) return rs;
  if (stats.kkt_fallbacks++ == 0)
    spdlog::warn(
        "trajectory generator: the KKT solver failed ({}; Ipopt returned status {}); the solve "
        "is retried with MUMPS, and so is every later one this happens to (counted as "
        "kkt_fallbacks in the MPC statistics, not logged again)",
        kkt::last_unrecoverable_error(), static_cast<int>(rs));
  if (Ipopt::IsNull(fallback.app)) fallback.app = make_solver(options, "mumps");
  nlp->restart_deadline();
  sol.message.clear();
  sol.kkt_fallback = true;
  return run(fallback, warm, sol.message);
}

// One solve from the current guess: status, iterations and violation into sol, J into
// objective. True when its plan may be used.
bool TrajectoryGenerator::Impl::attempt(bool warm, MpcSolution& sol, double& objective) {
  const Ipopt::ApplicationReturnStatus rs = run_with_fallback(warm, sol);
  sol.iterations = nlp->iterations();
  sol.status = status_of(rs, nlp->timed_out());
  sol.max_violation = nlp->max_violation();
  // J from our own evaluation of the returned plan (Ipopt reports a stale value when stopped).
  objective = nlp->z().empty() ? NAN : nlp->objective_at(nlp->z());
  const bool converged =
      sol.status == SolveStatus::Optimal || sol.status == SolveStatus::Acceptable;
  // An iteration-limited solve is still used when its plan is feasible: it is safe, just
  // not optimal, and stopping the arm would be worse.
  const bool feasible = sol.max_violation <= 10.0 * options.constraint_tolerance;
  return std::isfinite(objective) && feasible &&
         (converged || sol.status == SolveStatus::MaxIterations);
}

void TrajectoryGenerator::Impl::fill_plan(MpcSolution& sol) const {
  const auto& z = nlp->z();
  const auto& meas = nlp->measured();
  const int N = options.horizon;
  for (int a = 0; a < static_cast<int>(arms.size()); ++a) {
    ArmPlan p;
    p.arm = arms[a];
    for (int k = 1; k <= N; ++k) {
      Vec3 x(z[nlp->variable_index(k, a, 0)], z[nlp->variable_index(k, a, 1)],
             z[nlp->variable_index(k, a, 2)]);
      const double psi = z[nlp->variable_index(k, a, 3)];
      const Vec3 prev =
          k == 1 ? Vec3(meas[4 * a], meas[4 * a + 1], meas[4 * a + 2]) : p.positions.back();
      const double prev_psi = k == 1 ? meas[4 * a + 3] : p.yaws.back();
      p.velocities.push_back((x - prev) / options.dt);
      p.yaw_rates.push_back((psi - prev_psi) / options.dt);
      p.positions.push_back(x);
      p.yaws.push_back(psi);
    }
    sol.arms.push_back(std::move(p));
  }
}

MpcSolution TrajectoryGenerator::solve(const SceneState& scene) {
  MpcSolution sol = solve_once(scene);
  MpcStats& st = impl_->stats;
  ++st.solves;
  st.holds += sol.hold ? 1 : 0;
  st.iterations += sol.iterations;
  return sol;
}

MpcSolution TrajectoryGenerator::solve_once(const SceneState& scene) {
  Impl& m = *impl_;
  MpcSolution sol;
  const int N = m.options.horizon;
  auto hold = [&](std::string message) {
    sol.arms = hold_plan(scene, m.arms, N);
    sol.hold = true;
    if (sol.message.empty()) sol.message = std::move(message);
    m.have_previous = false;
    return sol;
  };
  if (!m.program) return hold("no formulation");
  for (const auto& a : m.arms) {
    const ArmState* arm = scene.arm(a);
    if (!arm || !arm->position.allFinite() || !std::isfinite(arm->psi))
      return hold("no valid state for arm \"" + a + "\"");
  }
  HorizonNlp& nlp = *m.nlp;
  try {
    nlp.set_scene(scene, m.arms);
  } catch (const std::exception& e) {
    return hold(e.what());
  }

  const bool warm = m.options.warm_start && m.have_previous;
  if (warm)
    m.warm_start_guess();
  else
    nlp.set_cold_guess();

  const auto t0 = std::chrono::steady_clock::now();
  nlp.set_deadline(t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(m.options.max_solve_time_s)));
  double objective = NAN;
  bool usable = m.attempt(warm, sol, objective);
  if (!usable && warm && !nlp.timed_out()) {
    // A warm start that the new state made infeasible (the arm off its plan by more than a
    // step) can stall a barrier started that small: once more from the measured state, cold.
    ++m.stats.cold_retries;
    const int warm_iterations = sol.iterations;
    nlp.set_cold_guess();
    nlp.restart_deadline();
    sol.message.clear();
    usable = m.attempt(false, sol, objective);
    sol.iterations += warm_iterations;
  }
  sol.solve_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!usable)
    return hold(std::string("solver: ") + to_string(sol.status) +
                (nlp.timed_out() ? " (time limit)" : "") + " (max violation " +
                std::to_string(sol.max_violation) + ")");

  m.fill_plan(sol);
  sol.hold = false;
  sol.objective = objective;
  sol.objective_delta = m.have_previous ? sol.objective - m.previous_objective
                                        : std::numeric_limits<double>::infinity();
  sol.stage_objective = nlp.first_stage_objective();
  m.previous_objective = sol.objective;
  m.have_previous = true;
  return sol;
}

}  // namespace narrate::mpc
