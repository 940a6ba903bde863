#include "narrate/mpc/trajectory_generator.hpp"

#include <IpIpoptApplication.hpp>

#include <chrono>
#include <cstdlib>
#include <cmath>
#include <stdexcept>

#include "horizon_nlp.hpp"
#include "narrate/kkt/ipopt_ma27.hpp"

namespace narrate::mpc {

const char* to_string(SolveStatus s) {
  switch (s) {
    case SolveStatus::Optimal: return "optimal";
    case SolveStatus::Acceptable: return "acceptable";
    case SolveStatus::MaxIterations: return "max_iterations";
    case SolveStatus::Infeasible: return "infeasible";
    case SolveStatus::Failed: return "failed";
  }
  return "failed";
}

struct TrajectoryGenerator::Impl {
  MpcOptions options;
  std::vector<std::string> arms;
  std::shared_ptr<const StageProgram> program;
  Ipopt::SmartPtr<HorizonNlp> nlp;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
  bool optimized_once = false;
  bool have_previous = false;  // a usable previous solution to warm start from
  double previous_objective = 0.0;

  explicit Impl(MpcOptions o) : options(std::move(o)) {
    if (options.horizon < 1 || options.horizon > 200)
      throw std::invalid_argument("MPC horizon must be in 1..200");
    if (!(options.dt > 0.0)) throw std::invalid_argument("MPC dt must be > 0");
    app = IpoptApplicationFactory();
    auto opt = app->Options();
    opt->SetIntegerValue("print_level", options.solver_print_level);
    if (options.solver_print_level > 0) opt->SetStringValue("print_timing_statistics", "yes");
    opt->SetStringValue("sb", "yes");
    opt->SetStringValue("hessian_approximation", "exact");
    if (options.linear_solver == "ldl") {
      kkt::install_ipopt_ma27();
      opt->SetStringValue("linear_solver", "ma27");
    } else if (options.linear_solver == "mumps") {
      opt->SetStringValue("linear_solver", "mumps");
      // MUMPS over-allocates its workspace tenfold by default; on problems this small the
      // fresh pages cost more than the factorization itself.
      opt->SetIntegerValue("mumps_mem_percent", 5);
    } else {
      throw std::invalid_argument("unknown MPC linear solver \"" + options.linear_solver +
                                  "\" (ldl, mumps)");
    }
    opt->SetNumericValue("tol", options.tolerance);
    opt->SetNumericValue("constr_viol_tol", options.constraint_tolerance);
    opt->SetNumericValue("acceptable_tol", 1e-4);
    opt->SetIntegerValue("acceptable_iter", 5);
    opt->SetIntegerValue("max_iter", options.max_iterations);
    // No max_cpu_time: in Ipopt 3.11 it counts from the first solve, not from each
    // ReOptimizeTNLP; the per-solve wall-clock limit is HorizonNlp's deadline.
    // Adaptive barrier updates: fewer iterations than monotone both cold (14 vs 16 on the
    // benchmark) and warm (0.9 vs 1.9 per step), at equal or lower cost J.
    opt->SetStringValue("mu_strategy", "adaptive");
    opt->SetNumericValue("warm_start_bound_push", 1e-9);
    opt->SetNumericValue("warm_start_slack_bound_push", 1e-9);
    opt->SetNumericValue("warm_start_mult_bound_push", 1e-9);
    for (const auto& [name, value] : options.solver_options) {
      char* end = nullptr;
      const long as_int = std::strtol(value.c_str(), &end, 10);
      bool ok;
      if (!value.empty() && *end == '\0') {
        ok = opt->SetIntegerValue(name, static_cast<Ipopt::Index>(as_int)) ||
             opt->SetNumericValue(name, static_cast<double>(as_int));
      } else {
        const double as_double = std::strtod(value.c_str(), &end);
        ok = (!value.empty() && *end == '\0') ? opt->SetNumericValue(name, as_double)
                                              : opt->SetStringValue(name, value);
      }
      if (!ok)
        throw std::invalid_argument("Ipopt option " + name + " = " + value +
                                    " is unknown or out of range");
    }
    // Initialize("") : never read an ipopt.opt lying in the working directory.
    if (app->Initialize("") != Ipopt::Solve_Succeeded)
      throw std::runtime_error("Ipopt failed to initialize");
  }
};

TrajectoryGenerator::TrajectoryGenerator(MpcOptions options)
    : impl_(std::make_unique<Impl>(std::move(options))) {}
TrajectoryGenerator::~TrajectoryGenerator() = default;
TrajectoryGenerator::TrajectoryGenerator(TrajectoryGenerator&&) noexcept = default;
TrajectoryGenerator& TrajectoryGenerator::operator=(TrajectoryGenerator&&) noexcept = default;

const MpcOptions& TrajectoryGenerator::options() const { return impl_->options; }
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
  impl_->optimized_once = false;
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

MpcSolution TrajectoryGenerator::solve(const SceneState& scene) {
  Impl& m = *impl_;
  MpcSolution sol;
  const int N = m.options.horizon;
  if (!m.program) {
    sol.arms = hold_plan(scene, m.arms, N);
    sol.message = "no formulation";
    return sol;
  }
  for (const auto& a : m.arms) {
    const ArmState* arm = scene.arm(a);
    if (!arm || !arm->position.allFinite() || !std::isfinite(arm->psi)) {
      sol.arms = hold_plan(scene, m.arms, N);
      sol.message = "no valid state for arm \"" + a + "\"";
      return sol;
    }
  }
  HorizonNlp& nlp = *m.nlp;
  try {
    nlp.set_scene(scene, m.arms);
  } catch (const std::exception& e) {
    sol.arms = hold_plan(scene, m.arms, N);
    sol.message = e.what();
    return sol;
  }

  const int A = static_cast<int>(m.arms.size());
  const bool warm = m.options.warm_start && m.have_previous;
  if (warm) {
    // Shift the previous solution one stage forward; the last stage repeats.
    const int S = 4 * A;
    auto shift = [&](const std::vector<double>& v, int block, int blocks, int tail) {
      std::vector<double> out(v.size());
      for (int k = 0; k < blocks; ++k) {
        const int from = std::min(k + 1, blocks - 1);
        std::copy_n(v.begin() + from * block, block, out.begin() + k * block);
      }
      std::copy(v.end() - tail, v.end(), out.end() - tail);
      return out;
    };
    const int stage_rows = nlp.num_constraints() - nlp.num_variables();
    const int rows_per_stage = stage_rows / N;
    std::vector<double> lambda(nlp.lambda().size());
    {
      const auto stage_part = std::vector<double>(nlp.lambda().begin(), nlp.lambda().begin() + stage_rows);
      const auto vel_part = std::vector<double>(nlp.lambda().begin() + stage_rows, nlp.lambda().end());
      const auto a = shift(stage_part, rows_per_stage, N, 0);
      const auto b = shift(vel_part, S, N, 0);
      std::copy(a.begin(), a.end(), lambda.begin());
      std::copy(b.begin(), b.end(), lambda.begin() + stage_rows);
    }
    nlp.set_guess(shift(nlp.z(), S, N, 0), shift(nlp.z_l(), S, N, 0), shift(nlp.z_u(), S, N, 0),
                  std::move(lambda), true);
  } else {
    nlp.set_cold_guess();
  }
  auto opt = m.app->Options();
  opt->SetStringValue("warm_start_init_point", warm ? "yes" : "no");
  // Same NLP object, same structure: the linear solver keeps its analysis (and our LDL^T its
  // order) from the previous solve.
  opt->SetStringValue("warm_start_same_structure", m.optimized_once ? "yes" : "no");

  const auto t0 = std::chrono::steady_clock::now();
  nlp.set_deadline(t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(m.options.max_solve_time_s)));
  Ipopt::ApplicationReturnStatus rs;
  try {
    rs = m.optimized_once ? m.app->ReOptimizeTNLP(m.nlp) : m.app->OptimizeTNLP(m.nlp);
  } catch (const Ipopt::IpoptException& e) {
    rs = Ipopt::Unrecoverable_Exception;
    sol.message = "solver exception: " + e.Message();
  } catch (const std::exception& e) {
    rs = Ipopt::NonIpopt_Exception_Thrown;
    sol.message = std::string("solver exception: ") + e.what();
  }
  // ReOptimizeTNLP needs a problem that OptimizeTNLP has set up.
  m.optimized_once = m.optimized_once || (rs != Ipopt::Invalid_Option &&
                                          rs != Ipopt::Invalid_Problem_Definition &&
                                          rs != Ipopt::Unrecoverable_Exception &&
                                          rs != Ipopt::NonIpopt_Exception_Thrown &&
                                          rs != Ipopt::Internal_Error);
  sol.solve_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  sol.iterations = nlp.iterations();

  switch (rs) {
    case Ipopt::Solve_Succeeded: sol.status = SolveStatus::Optimal; break;
    case Ipopt::Solved_To_Acceptable_Level: sol.status = SolveStatus::Acceptable; break;
    case Ipopt::Maximum_Iterations_Exceeded:
    case Ipopt::Maximum_CpuTime_Exceeded: sol.status = SolveStatus::MaxIterations; break;
    case Ipopt::User_Requested_Stop:
      sol.status = nlp.timed_out() ? SolveStatus::MaxIterations : SolveStatus::Failed;
      break;
    case Ipopt::Infeasible_Problem_Detected:
    case Ipopt::Restoration_Failed:
    case Ipopt::Not_Enough_Degrees_Of_Freedom: sol.status = SolveStatus::Infeasible; break;
    default: sol.status = SolveStatus::Failed; break;
  }
  sol.max_violation = nlp.max_violation();
  // J from our own evaluation of the returned plan (Ipopt reports a stale value when stopped).
  const double objective = nlp.z().empty() ? NAN : nlp.objective_at(nlp.z());
  const bool converged = sol.status == SolveStatus::Optimal || sol.status == SolveStatus::Acceptable;
  // An iteration-limited solve is still used when its plan is feasible: it is safe, just
  // not optimal, and stopping the arm would be worse.
  const bool feasible = sol.max_violation <= 10.0 * m.options.constraint_tolerance;
  const bool usable = std::isfinite(objective) && feasible &&
                      (converged || sol.status == SolveStatus::MaxIterations);
  if (!usable) {
    sol.arms = hold_plan(scene, m.arms, N);
    sol.hold = true;
    if (sol.message.empty())
      sol.message = std::string("solver: ") + to_string(sol.status) +
                    (nlp.timed_out() ? " (time limit)" : "") +
                    " (max violation " + std::to_string(sol.max_violation) + ")";
    m.have_previous = false;
    return sol;
  }

  const auto& z = nlp.z();
  const auto& meas = nlp.measured();
  for (int a = 0; a < A; ++a) {
    ArmPlan p;
    p.arm = m.arms[a];
    for (int k = 1; k <= N; ++k) {
      Vec3 x(z[nlp.variable_index(k, a, 0)], z[nlp.variable_index(k, a, 1)],
             z[nlp.variable_index(k, a, 2)]);
      const double psi = z[nlp.variable_index(k, a, 3)];
      const Vec3 prev = k == 1 ? Vec3(meas[4 * a], meas[4 * a + 1], meas[4 * a + 2])
                               : p.positions.back();
      const double prev_psi = k == 1 ? meas[4 * a + 3] : p.yaws.back();
      p.velocities.push_back((x - prev) / m.options.dt);
      p.yaw_rates.push_back((psi - prev_psi) / m.options.dt);
      p.positions.push_back(x);
      p.yaws.push_back(psi);
    }
    sol.arms.push_back(std::move(p));
  }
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
