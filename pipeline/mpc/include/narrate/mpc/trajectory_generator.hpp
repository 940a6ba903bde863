#pragma once
// The Trajectory Generator (paper §IV, DESIGN §6): an NMPC over the point-mass model
// x(t+1) = x(t) + u(t) dt of each arm's (x, y, z, psi), whose stage cost and constraints are an
// OD formulation, solved by Ipopt at every control step with warm starts.

#include <Eigen/Core>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "narrate/core/scene.hpp"
#include "narrate/dialect/formulation.hpp"
#include "narrate/mpc/stage_program.hpp"

namespace narrate::mpc {

/// Settings of the MPC. Defaults are the paper's reference values where it gives them.
struct MpcOptions {
  int horizon = 15;                                ///< N stages
  double dt = 0.05;                                ///< s between stages
  double max_speed = 0.2;                          ///< |u| per axis, m/s
  double max_yaw_rate = 1.0;                       ///< |d psi / dt|, rad/s
  double yaw_limit = 2.7;                          ///< |psi| <= yaw_limit, rad
  Eigen::Vector3d workspace_min{-0.3, -0.9, 0.0};  ///< z >= 0: above the table top
  Eigen::Vector3d workspace_max{1.1, 0.9, 0.9};
  double velocity_weight = 1e-3;  ///< regularisation on |u|^2 (m/s)^-2
  double yaw_rate_weight = 1e-4;  ///< regularisation on (d psi / dt)^2
  std::vector<Eigen::Vector3d> gripper_points = StageOptions{}.gripper_points;
  bool objective_only = false;  ///< drop the OD constraints (NARRATE† ablation)

  // Solver settings (tuned for MPC; see README "Trajectory Generator").
  /// KKT linear solver inside Ipopt: "ldl" (this project's sparse LDL^T, made for these small
  /// banded systems) or "mumps" (Debian's Ipopt default; ~0.1 ms of fixed cost per call).
  std::string linear_solver = "ldl";
  double tolerance = 1e-6;
  /// Ipopt's barrier parameter at the start of a cold solve (a new formulation, or after a
  /// hold) and of a warm-started one, whose shifted solution is nearly optimal already.
  double cold_mu_init = 1e-2;
  double warm_mu_init = 1e-8;
  double constraint_tolerance = 1e-5;
  int max_iterations = 200;
  double max_solve_time_s = 0.5;
  bool warm_start = true;
  int solver_print_level = 0;  ///< Ipopt's print_level (0 silent .. 12), for diagnosis
  /// Further Ipopt options, applied last ("name", "value"); numbers are detected. An unknown
  /// option or a bad value is an std::invalid_argument from the constructor.
  std::vector<std::pair<std::string, std::string>> solver_options;
};

/// Outcome of one solve.
enum class SolveStatus { Optimal, Acceptable, MaxIterations, Infeasible, Failed };
const char* to_string(SolveStatus status);

/// The planned motion of one arm over the horizon.
struct ArmPlan {
  std::string arm;
  std::vector<Vec3> positions;   ///< x_1 .. x_N
  std::vector<double> yaws;      ///< psi_1 .. psi_N
  std::vector<Vec3> velocities;  ///< u_0 .. u_{N-1}
  std::vector<double> yaw_rates;
};

/// One receding-horizon solution.
struct MpcSolution {
  std::vector<ArmPlan> arms;
  double objective =
      0.0;  ///< J: the optimal MPC cost (OD objective summed over the horizon + regularisation)
  /// J - J of the previous step with the same formulation; +inf on a formulation's first step.
  double objective_delta = std::numeric_limits<double>::infinity();
  double stage_objective = 0.0;  ///< the OD objective at the first planned state
  SolveStatus status = SolveStatus::Failed;
  int iterations = 0;
  double solve_time_s = 0.0;
  double max_violation = 0.0;  ///< largest constraint violation of the returned plan
  /// True when the solve failed: the plan is "stay where you are" and the arms must hold.
  bool hold = true;
  /// Solved by MUMPS after the project's KKT solver failed (MpcStats::kkt_fallbacks).
  bool kkt_fallback = false;
  std::string message;
};

/// Counters over a TrajectoryGenerator's lifetime.
struct MpcStats {
  long solves = 0;
  long holds = 0;
  long iterations = 0;
  /// Warm-started solves that failed and were solved again from the measured state.
  long cold_retries = 0;
  /// Solves retried with MUMPS because the project's KKT solver failed in a way Ipopt cannot
  /// recover from (README "Why our own KKT solver").
  long kkt_fallbacks = 0;
};

/// The MPC. Not thread-safe; one per control loop.
class TrajectoryGenerator {
 public:
  explicit TrajectoryGenerator(MpcOptions options = {});
  ~TrajectoryGenerator();
  TrajectoryGenerator(TrajectoryGenerator&&) noexcept;
  TrajectoryGenerator& operator=(TrajectoryGenerator&&) noexcept;

  /// Compiles a formulation for the given arms (their order is the plan's order). Everything
  /// symbolic happens here, once; solve() only evaluates.
  void set_formulation(const dialect::Formulation& formulation,
                       const std::vector<std::string>& arms);
  bool has_formulation() const;
  const StageProgram& program() const;

  /// Solves at the scene's current state (arm positions/yaws, x0, objects, t).
  MpcSolution solve(const SceneState& scene);

  /// Forgets the previous solution: the next solve starts cold.
  void reset_warm_start();
  const MpcOptions& options() const;
  const MpcStats& stats() const;

 private:
  MpcSolution solve_once(const SceneState& scene);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A plan that holds the arms where they are: zero velocity over the horizon.
std::vector<ArmPlan> hold_plan(const SceneState& scene, const std::vector<std::string>& arms,
                               int horizon);

/// Applies the first input of a plan to the point-mass model: x <- x + u_0 dt, psi likewise.
void step_point_mass(SceneState& scene, const std::vector<ArmPlan>& plan, double dt);

}  // namespace narrate::mpc
