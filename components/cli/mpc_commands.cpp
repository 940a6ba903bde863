// narrate mpc solve: receding-horizon steps of the Trajectory Generator on the point-mass model.

#include <spdlog/spdlog.h>

#include <algorithm>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "narrate/core/scene_json.hpp"
#include "narrate/mpc/trajectory_generator.hpp"

namespace narrate::cli {
namespace {

using nlohmann::json;

json vec(const Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
  return v[std::min(i, v.size() - 1)];
}

int mpc_solve(const std::vector<std::string>& args) {
  std::string scene_path, od_path;
  int steps = 1;
  int horizon = 15;
  double dt = 0.05, max_speed = 0.2;
  bool objective_only = false, cold = false;
  int solver_log = 0;
  ArgParser p("mpc solve",
              "Runs K receding-horizon steps of the MPC on the paper's point-mass model\n"
              "(x <- x + u_0 dt after every solve) and prints JSON: executed states, J and dJ per\n"
              "step, and solve statistics. A failed solve holds the arms (zero velocity).");
  p.option("--scene", "SCENE.json", "robots, objects and t at the start", &scene_path);
  p.option("--od", "OD.json", "the OD answer", &od_path);
  p.option("--steps", "K", "number of receding-horizon steps (default 1)", &steps);
  p.option("--horizon", "N", "stages (default 15)", &horizon);
  p.option("--dt", "SECONDS", "stage length (default 0.05)", &dt);
  p.option("--max-speed", "M_PER_S", "velocity bound per axis (default 0.2)", &max_speed);
  p.flag("--objective-only", "drop the OD constraints (NARRATE† ablation)", &objective_only);
  p.flag("--cold", "no warm start between steps", &cold);
  p.option("--solver-log", "LEVEL", "Ipopt print level on stderr (0 silent, 5 per iteration)",
           &solver_log);
  p.require("--scene");
  p.require("--od");
  if (!p.parse(args)) return kExitOk;
  if (steps < 1 || steps > 100000) throw UsageError{"--steps must be in 1..100000"};
  if (horizon < 1 || horizon > 200) throw UsageError{"--horizon must be in 1..200"};
  if (!(dt > 0.0 && dt <= 1.0)) throw UsageError{"--dt must be in (0, 1]"};
  if (!(max_speed > 0.0)) throw UsageError{"--max-speed must be > 0"};

  SceneState scene = parse_scene_json(read_text_file(scene_path), scene_path);
  const auto answer = dialect::parse_od_answer(read_text_file(od_path));
  const auto formulation = dialect::compile(answer, dialect::Environment::from_scene(scene));

  mpc::MpcOptions options;
  options.horizon = horizon;
  options.dt = dt;
  options.max_speed = max_speed;
  options.objective_only = objective_only;
  options.warm_start = !cold;
  options.solver_print_level = std::clamp(solver_log, 0, 12);
  mpc::TrajectoryGenerator tg(options);
  const auto arms = scene.arm_names();
  tg.set_formulation(formulation, arms);

  json out;
  out["steps"] = json::array();
  std::vector<double> times;
  int holds = 0, total_iterations = 0;
  for (int k = 0; k < steps; ++k) {
    const auto sol = tg.solve(scene);
    times.push_back(sol.solve_time_s);
    total_iterations += sol.iterations;
    if (sol.hold) {
      ++holds;
      spdlog::warn("step {}: {} — holding", k, sol.message);
    }
    mpc::step_point_mass(scene, sol.arms, dt);
    json step{{"t", scene.t},
              {"J", sol.hold ? json(nullptr) : json(sol.objective)},
              {"dJ", std::isfinite(sol.objective_delta) ? json(sol.objective_delta) : json(nullptr)},
              {"stage_objective", sol.hold ? json(nullptr) : json(sol.stage_objective)},
              {"status", mpc::to_string(sol.status)},
              {"hold", sol.hold},
              {"iterations", sol.iterations},
              {"solve_time_ms", sol.solve_time_s * 1e3},
              {"max_violation", std::isfinite(sol.max_violation) ? json(sol.max_violation) : json(nullptr)}};
    json robots = json::array();
    for (const auto& name : arms) {
      const ArmState* a = scene.arm(name);
      robots.push_back({{"name", name}, {"x", vec(a->position)}, {"psi", a->psi}});
    }
    step["robots"] = robots;
    out["steps"].push_back(step);
  }
  json final_robots = json::array();
  for (const auto& name : arms) {
    const ArmState* a = scene.arm(name);
    final_robots.push_back({{"name", name}, {"x", vec(a->position)}, {"psi", a->psi}});
  }
  out["final"] = {{"t", scene.t}, {"robots", final_robots}};
  out["stats"] = {{"steps", steps},
                  {"holds", holds},
                  {"median_solve_ms", percentile(times, 0.5) * 1e3},
                  {"p99_solve_ms", percentile(times, 0.99) * 1e3},
                  {"max_solve_ms", percentile(times, 1.0) * 1e3},
                  {"mean_iterations", static_cast<double>(total_iterations) / steps},
                  {"variables", tg.program().num_arms() * 4 * horizon},
                  {"stage_equalities", tg.program().num_equalities()},
                  {"stage_inequalities", tg.program().num_inequalities()}};
  std::cout << out.dump() << "\n";
  return holds == steps ? kExitTaskFailed : kExitOk;
}

}  // namespace

void register_mpc_commands(Registry& registry) {
  registry.add({{"mpc", "solve"}, "run K receding-horizon MPC steps on the point-mass model", mpc_solve});
}

}  // namespace narrate::cli
