// narrate run: one episode in this process (simulator, MPC, trackers, judge).

#include <spdlog/spdlog.h>

#include <iostream>
#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "narrate/core/error.hpp"
#include "narrate/runner/in_process.hpp"

namespace narrate::cli {
namespace {

using nlohmann::json;

json result_json(const runner::RunResult& r, const runner::RunOptions& o) {
  json objects = json::object();
  for (const auto& [name, p] : r.final_objects) objects[name] = {p[0], p[1], p[2]};
  json measures = json::object();
  for (const auto& [name, v] : r.measures)
    measures[name] = std::isfinite(v) ? json(v) : json(nullptr);
  const auto& st = r.statistics;
  std::vector<double> times = st.solve_times;
  std::sort(times.begin(), times.end());
  return {
      {"task", o.task},
      {"seed", o.seed},
      {"success", r.success},
      {"collision", r.collision},
      {"planning_failure", r.planning_failure},
      {"code_failure", r.code_failure},
      {"time_s", r.time_s},
      {"ee_distance_m", r.ee_distance_m},
      {"steps_done", r.steps_done},
      {"steps_total", r.steps_total},
      {"reasons", r.reasons},
      {"measures", measures},
      {"final_objects", objects},
      {"mpc",
       {{"solves", st.solves},
        {"holds", st.holds},
        {"solve_ms_median", times.empty() ? 0.0 : times[times.size() / 2] * 1e3},
        {"solve_ms_p99",
         times.empty() ? 0.0 : times[std::min(times.size() - 1, times.size() * 99 / 100)] * 1e3}}},
      {"tracking_rms_mm", st.tracking_rms() * 1e3},
      {"tracking_max_mm", st.tracking_max * 1e3},
      {"real_time_factor", r.real_time_factor}};
}

int run(const std::vector<std::string>& args) {
  runner::RunOptions o;
  std::string plan_path;
  int seed = 1;
  bool as_json = false, objective_only = false, quiet = false;
  double time_limit = 0.0;
  ArgParser p("run",
              "Runs one episode in this process: the Bullet simulator, the Trajectory Generator,\n"
              "the Trajectory Trackers and the judge, in lockstep at 1 kHz. The plan is a file of\n"
              "sub-tasks with their OD answers (the paper's expert-as-TP-and-OD mode).\n"
              "Exit 0 on success, 1 when the task failed, 2 for bad input.");
  p.option("--task", "TASK", "stack, pyramid, l, clean, wet, steak", &o.task);
  p.option("--seed", "S", "scene seed (default 1)", &seed);
  p.option("--plan", "FILE", "scripted plan: {\"tasks\": [{\"text\", \"od\"}, ...]}", &plan_path);
  p.option("--query", "TEXT", "the instruction the judge checks (default: the paper's)", &o.query);
  p.option("--video", "FILE.mp4", "record the viewer camera", &o.video_path);
  p.option("--time-limit", "S", "sim seconds (default: the task's)", &time_limit);
  p.flag("--objective-only", "drop the OD constraints (NARRATE† ablation)", &objective_only);
  p.flag("--json", "last stdout line: the verdict as one JSON object", &as_json);
  p.flag("--quiet", "no progress lines", &quiet);
  p.require("--task");
  p.require("--plan");
  if (!p.parse(args)) return kExitOk;
  if (seed < 0) throw UsageError{"--seed must be >= 0"};
  if (time_limit < 0.0) throw UsageError{"--time-limit must be >= 0"};
  o.seed = static_cast<unsigned>(seed);
  o.time_limit = time_limit;
  o.mpc.objective_only = objective_only;
  o.plan =
      episode::parse_plan_file(read_text_file(plan_path), runner::task_arms(o.task), plan_path);
  if (!quiet) o.progress = [](const std::string& l) { std::cout << l << "\n" << std::flush; };
  spdlog::info("run: task {} seed {} plan {} ({} steps)", o.task, o.seed, plan_path, o.plan.size());

  const runner::RunResult r = run_episode(o);
  if (!quiet) {
    std::cout << (r.success ? "SUCCESS" : "FAILED") << ": task " << o.task << ", seed " << o.seed
              << ", " << r.time_s << " s, end-effector path " << r.ee_distance_m << " m"
              << (r.collision ? ", collision" : "") << (r.code_failure ? ", code failure" : "")
              << "\n";
    for (const auto& reason : r.reasons) std::cout << "  " << reason << "\n";
  }
  if (as_json) std::cout << result_json(r, o).dump() << "\n";
  return r.success ? kExitOk : kExitTaskFailed;
}

}  // namespace

void register_run_commands(Registry& registry) {
  registry.add({{"run"}, "run one episode (simulator + MPC + trackers) and judge it", run});
}

}  // namespace narrate::cli
