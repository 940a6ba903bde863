// narrate mpc solve: receding-horizon steps of the Trajectory Generator on the point-mass model.

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "narrate/core/scene_json.hpp"
#include "narrate/core/statistics.hpp"
#include "narrate/mpc/trajectory_generator.hpp"

namespace narrate::cli {
namespace {

using nlohmann::json;

json vec(const Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }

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
    json step{
        {"t", scene.t},
        {"J", sol.hold ? json(nullptr) : json(sol.objective)},
        {"dJ", std::isfinite(sol.objective_delta) ? json(sol.objective_delta) : json(nullptr)},
        {"stage_objective", sol.hold ? json(nullptr) : json(sol.stage_objective)},
        {"status", mpc::to_string(sol.status)},
        {"hold", sol.hold},
        {"iterations", sol.iterations},
        {"solve_time_ms", sol.solve_time_s * 1e3},
        {"max_violation",
         std::isfinite(sol.max_violation) ? json(sol.max_violation) : json(nullptr)}};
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
                  {"kkt_fallbacks", tg.stats().kkt_fallbacks},
                  {"variables", tg.program().num_arms() * 4 * horizon},
                  {"stage_equalities", tg.program().num_equalities()},
                  {"stage_inequalities", tg.program().num_inequalities()}};
  std::cout << out.dump() << "\n";
  return holds == steps ? kExitTaskFailed : kExitOk;
}

// The demo's embedded defaults: the benchmark scene (a) and its OD answer.
constexpr const char* kDemoScene = R"J({"t": 0.0,
 "robots": [{"name": "", "x": [0.33, 0.17, 0.03], "psi": 0.0}],
 "objects": [{"name": "blue_cube", "position": [0.5, 0.0, 0.02], "size": 0.04},
             {"name": "red_cube", "position": [0.42, 0.08, 0.02], "size": 0.04},
             {"name": "green_cube", "position": [0.56, -0.09, 0.02], "size": 0.04},
             {"name": "orange_cube", "position": [0.4, -0.07, 0.02], "size": 0.04}]})J";
constexpr const char* kDemoOd =
    R"J({"objective": "ca.norm_2(x - (blue_cube.position + np.array([0, 0, blue_cube.size])))**2",
 "equality_constraints": [],
 "inequality_constraints": ["blue_cube.size - ca.norm_2(x - blue_cube.position)",
                            "1.5 * red_cube.size - ca.norm_2(x - red_cube.position)",
                            "1.5 * green_cube.size - ca.norm_2(x - green_cube.position)",
                            "1.5 * orange_cube.size - ca.norm_2(x - orange_cube.position)"]})J";

// Largest stage inequality (<= 0 means every constraint holds) at the scene's current state.
double worst_inequality(const mpc::StageProgram& p, const SceneState& s) {
  symbolic::Evaluator ev(p.values(), 1);
  std::vector<double> in(p.layout().size());
  p.layout().fill(s, in);
  for (std::uint32_t i = 0; i < in.size(); ++i) ev.input(i)[0] = in[i];
  for (int v = 0; v < static_cast<int>(p.variables().size()); ++v) {
    const auto& lv = p.variables()[v];
    const ArmState& arm = s.arms[lv.arm];
    ev.input(p.variable_input(v))[0] = lv.component < 3 ? arm.position[lv.component] : arm.psi;
  }
  ev.run();
  double worst = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < p.num_inequalities(); ++i)
    worst = std::max(worst, ev.output(static_cast<std::uint32_t>(1 + p.num_equalities() + i))[0]);
  return worst;
}

int mpc_demo(const std::vector<std::string>& args) {
  int steps = 30;
  ArgParser p("mpc demo",
              "The Trajectory Generator on its own: one arm moves above the blue cube around the\n"
              "other cubes on the point-mass model, from an embedded scene and OD answer.\n"
              "Exit 0 when the gripper ends within 5 mm of the target with every constraint held.");
  p.option("--steps", "K", "receding-horizon steps (default 30)", &steps);
  if (!p.parse(args)) return kExitOk;
  if (steps < 1 || steps > 10000) throw UsageError{"--steps must be in 1..10000"};

  SceneState scene = parse_scene_json(kDemoScene, "demo scene");
  const auto answer = dialect::parse_od_answer(kDemoOd);
  const auto formulation = dialect::compile(answer, dialect::Environment::from_scene(scene));
  mpc::TrajectoryGenerator tg;
  tg.set_formulation(formulation, {""});
  const Vec3 target = scene.object("blue_cube")->position + Vec3(0, 0, 0.04);

  std::cout << "NARRATE Trajectory Generator demo (paper eq. 9 point-mass model; N = "
            << tg.options().horizon << ", dt = " << tg.options().dt << " s)\n"
            << "sub-task: move above the blue cube avoiding the other cubes\n"
            << "  objective: " << answer.objective << "\n";
  for (const auto& c : answer.inequality_constraints)
    std::cout << "  subject to: " << c << " <= 0\n";
  std::cout << "  -> " << tg.program().num_inequalities()
            << " scalar inequalities per stage (collision-style ones at "
            << tg.options().gripper_points.size() << " gripper points)\n";

  std::vector<double> times;
  int holds = 0;
  double worst = -std::numeric_limits<double>::infinity();
  char line[256];
  for (int k = 0; k < steps; ++k) {
    const auto sol = tg.solve(scene);
    times.push_back(sol.solve_time_s);
    holds += sol.hold ? 1 : 0;
    mpc::step_point_mass(scene, sol.arms, tg.options().dt);
    const double w = worst_inequality(tg.program(), scene);
    worst = std::max(worst, w);
    const Vec3& x = scene.arms[0].position;
    if (k % 5 == 4 || k == steps - 1) {
      std::snprintf(line, sizeof line,
                    "t=%5.2f s  x=(%.3f, %.3f, %.3f)  J=%.5f  %2d it  %5.2f ms  %s\n", scene.t,
                    x.x(), x.y(), x.z(), sol.objective, sol.iterations, sol.solve_time_s * 1e3,
                    sol.hold ? "HOLD" : (w > 1e-4 ? "VIOLATION" : "constraints hold"));
      std::cout << line;
    }
  }
  const double error = (scene.arms[0].position - target).norm();
  const bool ok = error <= 0.005 && worst <= 1e-4 && holds == 0;
  std::snprintf(line, sizeof line,
                "%s: gripper %.1f mm from the target after %.2f s; largest constraint value %.2e "
                "(<= 0 holds); solve time median %.2f ms, p99 %.2f ms; %d holds\n",
                ok ? "success" : "FAILED", error * 1e3, scene.t, worst,
                percentile(times, 0.5) * 1e3, percentile(times, 0.99) * 1e3, holds);
  std::cout << line;
  return ok ? kExitOk : kExitTaskFailed;
}

}  // namespace

void register_mpc_commands(Registry& registry) {
  registry.add(
      {{"mpc", "solve"}, "run K receding-horizon MPC steps on the point-mass model", mpc_solve});
  registry.add(
      {{"mpc", "demo"}, "the MPC alone: one arm above the blue cube around the others", mpc_demo});
}

}  // namespace narrate::cli
