// narrate run: one episode in this process (simulator, MPC, trackers, judge).

#include <spdlog/spdlog.h>

#include <deque>
#include <iostream>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>
#include <utility>

#include "cli.hpp"
#include "narrate/core/error.hpp"
#include "narrate/language/backends.hpp"
#include "narrate/runner/in_process.hpp"
#include "narrate/runner/verdict.hpp"

namespace narrate::cli {
namespace {

using nlohmann::json;

// A line typed during an --interactive run: "tp: TEXT", "od: TEXT", or TEXT (to the TP).
class TerminalFeedback {
 public:
  TerminalFeedback() : lines_(std::make_shared<Lines>()) {
    // The reader blocks in getline until the user types or stdin closes, so it is detached;
    // it shares the queue, which outlives this object for as long as the thread runs.
    std::thread([lines = lines_] {
      for (std::string line; std::getline(std::cin, line);) {
        std::lock_guard<std::mutex> lock(lines->mutex);
        lines->queue.push_back(line);
      }
    }).detach();
  }
  std::optional<runner::Feedback> poll(double t) {
    std::lock_guard<std::mutex> lock(lines_->mutex);
    while (!lines_->queue.empty()) {
      std::string line = lines_->queue.front();
      lines_->queue.pop_front();
      if (line.find_first_not_of(" \t") == std::string::npos) continue;
      runner::Feedback f;
      f.at_s = t;
      if (line.rfind("od:", 0) == 0 || line.rfind("tp:", 0) == 0) {
        f.to_task_planner = line[0] == 't';
        line = line.substr(line.find_first_not_of(" \t", 3) == std::string::npos
                               ? 3
                               : line.find_first_not_of(" \t", 3));
      }
      f.text = line;
      return f;
    }
    return std::nullopt;
  }

 private:
  struct Lines {
    std::mutex mutex;
    std::deque<std::string> queue;
  };
  std::shared_ptr<Lines> lines_;
};

int run(const std::vector<std::string>& args) {
  runner::RunOptions o;
  LanguageFlags lang;
  PerceptionFlags seeing;
  int seed = 1;
  bool as_json = false, objective_only = false, quiet = false, interactive = false;
  double time_limit = 0.0;
  ArgParser p("run",
              "Runs one episode in this process: the Bullet simulator, the Trajectory Generator,\n"
              "the Trajectory Trackers and the judge, in lockstep at 1 kHz. The plan comes from\n"
              "the instruction (--query, default: the paper's for the task) through the Task\n"
              "Planner and the Optimization Designer of the chosen language backend, or from a\n"
              "plan file (--plan: the paper's expert-as-TP-and-OD mode).\n"
              "Exit 0 on success, 1 when the task failed, 2 for bad input.");
  p.option("--task", "TASK", "stack, pyramid, l, clean, wet, steak", &o.task);
  p.option("--robot", "NAME",
           "the arm model of every arm (default panda; narrate sim robots lists them)", &o.robot);
  p.option("--seed", "S", "scene seed (default 1)", &seed);
  p.option("--query", "TEXT", "the instruction (default: the paper's query for the task)",
           &o.query);
  lang.add(p);
  seeing.add(p);
  p.flag("--interactive",
         "read feedback from the terminal while the episode runs at real time (\"tp: ...\" or "
         "\"od: ...\")",
         &interactive);
  p.option("--video", "FILE.mp4", "record the viewer camera", &o.video_path);
  p.option("--time-limit", "S", "sim seconds (default: the task's)", &time_limit);
  p.flag("--objective-only", "drop the OD constraints (NARRATE† ablation)", &objective_only);
  p.flag("--json", "last stdout line: the verdict as one JSON object", &as_json);
  p.flag("--quiet", "no progress lines", &quiet);
  p.require("--task");
  if (!p.parse(args)) return kExitOk;
  if (seed < 0) throw UsageError{"--seed must be >= 0"};
  if (time_limit < 0.0) throw UsageError{"--time-limit must be >= 0"};
  o.seed = static_cast<unsigned>(seed);
  o.time_limit = time_limit;
  o.mpc.objective_only = objective_only;
  seeing.apply(o);
  if (!quiet) o.progress = [](const std::string& l) { std::cout << l << "\n" << std::flush; };

  const std::unique_ptr<language::LlmBackend> backend = lang.apply(o);
  spdlog::info("run: task {} seed {} {}", o.task, o.seed,
               backend ? "language backend " + backend->describe() : "plan " + lang.plan);
  std::unique_ptr<TerminalFeedback> terminal;
  if (interactive) {
    terminal = std::make_unique<TerminalFeedback>();
    o.real_time = true;
    o.poll_feedback = [&terminal] { return terminal->poll(0.0); };
    std::cout << "interactive: type \"tp: MESSAGE\" (re-plan) or \"od: MESSAGE\" (re-formulate the "
                 "current sub-task) and Enter while the robot moves\n"
              << std::flush;
  }

  runner::RunResult r;
  try {
    r = run_episode(o);
  } catch (const language::LlmError& e) {
    // The language backend could not answer (offline: outside its rules): bad input.
    throw InputError(e.what());
  }
  if (!quiet) {
    std::cout << (r.success ? "SUCCESS" : "FAILED") << ": task " << o.task << ", seed " << o.seed
              << ", " << r.time_s << " s, end-effector path " << r.ee_distance_m << " m";
    if (r.ee_distance_per_arm_m.size() > 1) {
      const char* sep = " (";
      for (const auto& [arm, d] : r.ee_distance_per_arm_m)
        std::cout << std::exchange(sep, ", ") << arm << " " << d << " m";
      std::cout << ")";
    }
    std::cout << (r.collision ? ", collision" : "") << (r.code_failure ? ", code failure" : "")
              << "\n";
    for (const auto& reason : r.reasons) std::cout << "  " << reason << "\n";
    if (r.perception) {
      const runner::PerceptionFigures& f = *r.perception;
      std::cout << "perception: " << f.frames << " frames, " << f.latency_ms_median
                << " ms per frame (p99 " << f.latency_ms_p99 << "), position error median "
                << f.error_mm_median << " mm, max " << f.error_mm_max << " mm"
                << (f.worst_object.empty() ? "" : " (" + f.worst_object + ")") << ", "
                << f.stale_waits << " holds for stale estimates\n";
    }
  }
  if (as_json) std::cout << runner::verdict_json(r, o.task, o.seed).dump() << "\n";
  return r.success ? kExitOk : kExitTaskFailed;
}

}  // namespace

void LanguageFlags::add(ArgParser& p) {
  p.option("--plan", "FILE",
           "scripted plan {\"tasks\": [{\"text\", \"od\"}, ...]} instead of the language module",
           &plan);
  p.option("--llm", "BACKEND", "offline (rule-based, not an LLM; default), openai, replay", &llm);
  p.option("--model", "NAME", "openai: the model (default gpt-4o)", &model);
  p.option("--base-url", "URL", "openai: the server's .../v1 (default https://api.openai.com/v1)",
           &base_url);
  p.option("--api-key-env", "VAR",
           "openai: environment variable with the key (default OPENAI_API_KEY)", &key_env);
  p.option("--cassette", "FILE", "replay: the recording to answer from", &cassette);
  p.option("--record-llm", "FILE", "record every request and answer (JSON lines) for --llm replay",
           &record);
  p.option("--attempts", "N", "answers per TP/OD request the parsers may reject (default 2)",
           &attempts);
  p.repeated("--feedback", "AT:tp|od:TEXT",
             "a person's message at sim time AT to the Task Planner or the Optimization Designer",
             &feedback);
  p.flag("--vision",
         "the Task Planner's requests also show the front camera's newest image (PNG, as an "
         "image content part)",
         &vision);
}

std::unique_ptr<language::LlmBackend> LanguageFlags::apply(runner::RunOptions& o) const {
  if (attempts < 1 || attempts > 10) throw UsageError{"--attempts must be 1 .. 10"};
  o.design_attempts = attempts;
  for (const auto& f : feedback) o.feedback.push_back(runner::parse_feedback(f));
  o.vision = vision;
  if (!plan.empty()) {
    if (vision)
      throw UsageError{"--vision shows the image to the Task Planner: it needs --llm, not --plan"};
    o.plan = episode::parse_plan_file(read_text_file(plan), runner::task_arms(o.task), plan);
    return nullptr;
  }
  language::BackendOptions b;
  b.kind = llm;
  if (!model.empty()) b.openai.model = model;
  if (!base_url.empty()) b.openai.base_url = base_url;
  if (!key_env.empty()) b.openai.api_key_env = key_env;
  b.cassette = cassette;
  b.record = record;
  auto backend = language::make_backend(b);
  o.llm = backend.get();
  return backend;
}

void PerceptionFlags::add(ArgParser& p) {
  p.flag("--perception",
         "perception in the loop: the two simulated RGB-D cameras at 10 Hz, the scene estimated "
         "from their frames (markers, depth); the plan is made on the estimate",
         &perception);
  p.option("--scene", "SOURCE",
           "what the language and MPC blocks plan on: ground_truth (default without "
           "--perception) or estimated (default with it; needs --perception)",
           &scene);
  p.repeated("--calibration", "FILE.yaml",
             "a camera's calibration (narrate perception calibrate); default: each camera is "
             "calibrated from the board before the episode",
             &calibrations);
  p.option("--stale-after", "S", "an object not observed for this long is stale (default 0.5)",
           &stale_after);
}

void PerceptionFlags::apply(runner::RunOptions& o) const {
  if (!scene.empty() && scene != "estimated" && scene != "ground_truth")
    throw UsageError{"--scene must be estimated or ground_truth, found \"" + scene + "\""};
  if (scene == "estimated" && !perception)
    throw UsageError{"--scene estimated needs --perception (the estimate comes from the cameras)"};
  if (!calibrations.empty() && !perception) throw UsageError{"--calibration needs --perception"};
  if (!(stale_after > 0.0)) throw UsageError{"--stale-after must be > 0"};
  o.perception.enabled = perception;
  o.perception.plan_on_estimate = scene != "ground_truth";
  o.perception.calibration_files = calibrations;
  o.perception.stale_after_s = stale_after;
}

void register_run_commands(Registry& registry) {
  registry.add({{"run"}, "run one episode (simulator + MPC + trackers) and judge it", run});
}

}  // namespace narrate::cli
