// narrate node sim|language|mpc|tracker: one participant of the multi-process pipeline.

#include <spdlog/spdlog.h>

#include <cstdlib>
#include <iostream>
#include <memory>

#include "cli.hpp"
#include "narrate/core/error.hpp"
#include "narrate/language/backends.hpp"
#include "narrate/nodes/nodes.hpp"
#include "narrate/runner/in_process.hpp"

namespace narrate::cli {
namespace {

int node(const std::string& kind, const std::vector<std::string>& args) {
  runner::RunOptions o;
  nodes::NodeOptions n;
  LanguageFlags lang;
  int seed = 1, domain = -1;
  bool as_json = false, objective_only = false, quiet = false, real_time = false;
  double time_limit = 0.0;
  ArgParser p(
      "node " + kind,
      "Runs the " + kind +
          " participant of an episode as its own Fast DDS participant. The participants\n"
          "of one run share --task, --seed, --domain and --partition (narrate launch sets\n"
          "them); they run in lockstep on the simulator's 1 kHz ticks. Flags that do not\n"
          "concern this participant are accepted and ignored, so one list fits all.\n"
          "Exit 0 (sim: success), 1 (sim: task failed), 2 bad input, 3 a participant vanished.");
  p.option("--task", "TASK", "stack, pyramid, l, clean, wet, steak", &o.task);
  p.option("--seed", "S", "scene seed (default 1)", &seed);
  p.option("--domain", "N", "DDS domain id (default: NARRATE_DOMAIN or 0)", &domain);
  p.option("--partition", "NAME", "DDS partition (default: NARRATE_PARTITION or \"narrate\")",
           &n.partition);
  p.option("--query", "TEXT", "the instruction (default: the paper's query for the task)",
           &o.query);
  lang.add(p);  // the language participant's; the others ignore them
  p.option("--video", "FILE.mp4", "sim: record the viewer camera", &o.video_path);
  p.option("--time-limit", "S", "sim: sim seconds (default: the task's)", &time_limit);
  p.flag("--objective-only", "mpc: drop the OD constraints (NARRATE† ablation)", &objective_only);
  p.flag("--real-time",
         "sim: pace the simulation at wall-clock speed (hardware, a person watching)", &real_time);
  p.flag("--json", "sim: last stdout line: the verdict as one JSON object", &as_json);
  p.flag("--quiet", "sim: no progress lines", &quiet);
  p.option("--wait-timeout", "S",
           "give up on a live but silent peer after S wall seconds (default 600)",
           &n.wait_timeout_s);
  p.require("--task");
  n.partition = env_string("NARRATE_PARTITION", "narrate");
  if (!p.parse(args)) return kExitOk;
  n.domain = dds_domain(domain);
  check_partition(n.partition);
  if (seed < 0) throw UsageError{"--seed must be >= 0"};
  if (time_limit < 0.0) throw UsageError{"--time-limit must be >= 0"};
  if (!(n.wait_timeout_s > 0.0)) throw UsageError{"--wait-timeout must be > 0"};
  n.drop_stream_every = env_int("NARRATE_DDS_DROP_EVERY", 0);
  if (n.drop_stream_every < 0) throw UsageError{"NARRATE_DDS_DROP_EVERY must be >= 0"};
  o.seed = static_cast<unsigned>(seed);
  o.time_limit = time_limit;
  o.real_time = real_time;
  o.mpc.objective_only = objective_only;
  runner::task_arms(o.task);  // an unknown task is bad input before anything starts

  if (kind == "sim") {
    if (!quiet) o.progress = [](const std::string& l) { std::cout << l << "\n" << std::flush; };
    return nodes::run_sim_node(o, n, as_json);
  }
  if (kind == "mpc") return nodes::run_mpc_node(o, n);
  if (kind == "tracker") return nodes::run_tracker_node(o, n);
  const std::unique_ptr<language::LlmBackend> backend = lang.apply(o);
  return nodes::run_language_node(o, n);
}

}  // namespace

void register_node_commands(Registry& registry) {
  for (const char* kind : {"sim", "language", "mpc", "tracker"}) {
    const std::string k = kind;
    registry.add({{"node", k},
                  "the " + k + " participant (Fast DDS) of a multi-process episode",
                  [k](const std::vector<std::string>& a) { return node(k, a); }});
  }
}

}  // namespace narrate::cli
