// narrate node sim|robot|language|mpc|tracker|camera|perception: one participant of the
// multi-process pipeline.

#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <sstream>

#include "cli.hpp"
#include "narrate/core/error.hpp"
#include "narrate/language/backends.hpp"
#include "narrate/nodes/nodes.hpp"
#include "narrate/runner/in_process.hpp"

namespace narrate::cli {
namespace {

// "front,side" -> {"front", "side"}; every name non-empty and given once.
std::vector<std::string> camera_list(const std::string& flag, const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  for (std::string name; std::getline(in, name, ',');) {
    if (name.empty()) throw UsageError{flag + " \"" + text + "\": an empty camera name"};
    for (const auto& n : out)
      if (n == name) throw UsageError{flag + " \"" + text + "\": " + name + " twice"};
    out.push_back(name);
  }
  if (out.empty()) throw UsageError{flag + ": no camera"};
  return out;
}

// The participant-specific flags of the camera and perception participants, and --scene.
struct PerceptionNodeFlags {
  nodes::CameraOptions camera;
  std::string scene = "ground_truth";
  std::string cameras;
  std::vector<std::string> calibrations;
  std::string cell;
  double stale_after = 0.5;
  void add(ArgParser& p) {
    p.option("--scene", "SOURCE",
             "language, mpc: plan on ground_truth (default, /scene/ground_truth) or estimated "
             "(/scene/estimated, the perception participant's)",
             &scene);
    p.option("--name", "NAME", "camera: which camera (front, side)", &camera.name);
    p.option("--source", "SOURCE",
             "camera: sim (default, rendered in lockstep), v4l2:/dev/videoN (colour only) or "
             "dir:PATH (camera_info.json, NNNNNN_color.png + NNNNNN_depth.png)",
             &camera.source);
    p.option("--rate", "HZ",
             "camera, perception, language (--vision): frames per second (default 10; sim: "
             "1 / rate a multiple of the MPC period 0.05 s)",
             &camera.rate_hz);
    p.option("--camera-info", "CI.json", "camera: the v4l2 camera's CameraInfo (required there)",
             &camera.camera_info);
    p.option("--cameras", "A,B", "perception: the cameras it reads (default front,side)", &cameras);
    p.repeated("--calibration", "FILE.yaml",
               "camera: its calibration (narrate perception calibrate), latched on "
               "/camera/NAME/calibration (sim default: calibrated from the board on the table); "
               "perception: a camera's, instead of what the camera latches",
               &calibrations);
    p.option("--cell", "FILE.json",
             "perception: what it looks for (narrate perception cell); default: the simulator's "
             "/perception/cell",
             &cell);
    p.option("--stale-after", "S",
             "perception: an object not observed for this long is stale (default 0.5)",
             &stale_after);
  }
  void apply(runner::RunOptions& o, nodes::NodeOptions& n) const {
    if (scene != "estimated" && scene != "ground_truth")
      throw UsageError{"--scene must be estimated or ground_truth, found \"" + scene + "\""};
    n.scene_estimated = scene == "estimated";
    if (!(camera.rate_hz > 0.0) || !std::isfinite(camera.rate_hz))
      throw UsageError{"--rate must be > 0"};
    if (!(stale_after > 0.0)) throw UsageError{"--stale-after must be > 0"};
    if (!cameras.empty()) o.perception.cameras = camera_list("--cameras", cameras);
    o.perception.calibration_files = calibrations;
    o.perception.cell_file = cell;
    o.perception.stale_after_s = stale_after;
    o.perception.frame_period_s = 1.0 / camera.rate_hz;
  }
};

// The --hardware flags: the link's numbers in range, and nothing that would hold up its clock.
void check_hardware(const nodes::HardwareOptions& h, bool real_time, const std::string& video) {
  if (!(h.latency_ms >= 0.0) || !std::isfinite(h.latency_ms))
    throw UsageError{"--latency-ms must be >= 0"};
  if (!(h.jitter_ms >= 0.0) || !std::isfinite(h.jitter_ms))
    throw UsageError{"--jitter-ms must be >= 0"};
  if (!(h.loss >= 0.0 && h.loss < 1.0)) throw UsageError{"--loss must be in [0, 1)"};
  if (h.max_missed < 1) throw UsageError{"--max-missed must be >= 1"};
  const bool link = h.latency_ms > 0.0 || h.jitter_ms > 0.0 || h.loss > 0.0;
  if (!h.enabled && (link || h.max_missed != nodes::HardwareOptions{}.max_missed))
    throw UsageError{"--latency-ms, --jitter-ms, --loss and --max-missed need --hardware"};
  if (h.enabled && real_time)
    throw UsageError{"--real-time: --hardware runs on the wall clock already"};
  if (h.enabled && !video.empty())
    throw UsageError{"--video: rendering each frame would hold up --hardware's 1 kHz clock"};
}

int node(const std::string& kind, const std::vector<std::string>& args) {
  runner::RunOptions o;
  nodes::NodeOptions n;
  LanguageFlags lang;
  PerceptionNodeFlags perception;
  int seed = 1, domain = -1;
  bool as_json = false, objective_only = false, quiet = false, real_time = false;
  std::string driver = "mock";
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
  p.option("--robot", "NAME",
           "sim, robot, camera, perception: the arm model of every arm (default panda); the "
           "others build their arms from /robot/cell",
           &o.robot);
  p.option("--seed", "S", "scene seed (default 1)", &seed);
  p.option("--domain", "N", "DDS domain id (default: NARRATE_DOMAIN or 0)", &domain);
  p.option("--partition", "NAME", "DDS partition (default: NARRATE_PARTITION or \"narrate\")",
           &n.partition);
  p.option("--query", "TEXT", "the instruction (default: the paper's query for the task)",
           &o.query);
  lang.add(p);  // the language participant's; the others ignore them
  perception.add(p);
  p.option("--video", "FILE.mp4", "sim: record the viewer camera", &o.video_path);
  p.option("--time-limit", "S", "sim, robot: seconds of the episode (default: the task's)",
           &time_limit);
  p.flag("--objective-only", "mpc: drop the OD constraints (NARRATE† ablation)", &objective_only);
  p.flag("--real-time",
         "sim: pace the simulation at wall-clock speed (hardware, a person watching)", &real_time);
  p.flag("--hardware",
         "sim, robot: run as the real arm would, on the wall clock at 1 kHz whether or not a "
         "command came, applying the newest (the others learn it from /robot/cell)",
         &n.hardware.enabled);
  p.option("--latency-ms", "MS", "--hardware: delay every command by MS (default 0)",
           &n.hardware.latency_ms);
  p.option("--jitter-ms", "MS", "--hardware: and by up to +-MS more, uniformly (default 0)",
           &n.hardware.jitter_ms);
  p.option("--loss", "P", "--hardware: lose this share of the commands, 0..1 (default 0)",
           &n.hardware.loss);
  p.option("--max-missed", "N",
           "--hardware: cycles in a row without a new command before the reflex stop "
           "(default 20, Franka's)",
           &n.hardware.max_missed);
  p.option("--driver", "NAME", "robot: which robot (mock: the arms' own dynamics, no objects)",
           &driver);
  p.flag("--json", "sim, robot: last stdout line: the verdict as one JSON object", &as_json);
  p.flag("--quiet", "sim, robot: no progress lines", &quiet);
  p.option("--wait-timeout", "S",
           "give up on a live but silent peer after S wall seconds (default 600)",
           &n.wait_timeout_s);
  p.option("--join-timeout", "S",
           "give up when the participants this one needs have not joined after S wall seconds "
           "(default 30)",
           &n.join_timeout_s);
  p.require("--task");
  if (kind == "camera") p.require("--name");
  n.partition = env_string("NARRATE_PARTITION", "narrate");
  if (!p.parse(args)) return kExitOk;
  n.domain = dds_domain(domain);
  check_partition(n.partition);
  if (seed < 0) throw UsageError{"--seed must be >= 0"};
  if (time_limit < 0.0) throw UsageError{"--time-limit must be >= 0"};
  if (!(n.wait_timeout_s > 0.0)) throw UsageError{"--wait-timeout must be > 0"};
  if (!(n.join_timeout_s > 0.0)) throw UsageError{"--join-timeout must be > 0"};
  check_hardware(n.hardware, real_time, o.video_path);
  n.drop_stream_every = env_int("NARRATE_DDS_DROP_EVERY", 0);
  if (n.drop_stream_every < 0) throw UsageError{"NARRATE_DDS_DROP_EVERY must be >= 0"};
  o.seed = static_cast<unsigned>(seed);
  o.time_limit = time_limit;
  o.real_time = real_time;
  o.mpc.objective_only = objective_only;
  perception.apply(o, n);
  runner::task_arms(o.task);  // an unknown task is bad input before anything starts

  if (kind == "sim" || kind == "robot") {
    if (!quiet) o.progress = [](const std::string& l) { std::cout << l << "\n" << std::flush; };
    if (kind == "robot") return nodes::run_robot_node(o, n, as_json, driver);
    return nodes::run_sim_node(o, n, as_json);
  }
  if (kind == "mpc") return nodes::run_mpc_node(o, n);
  if (kind == "tracker") return nodes::run_tracker_node(o, n);
  if (kind == "camera") return nodes::run_camera_node(o, n, perception.camera);
  if (kind == "perception") return nodes::run_perception_node(o, n);
  const std::unique_ptr<language::LlmBackend> backend = lang.apply(o);
  return nodes::run_language_node(o, n);
}

}  // namespace

void register_node_commands(Registry& registry) {
  for (const char* kind : {"sim", "robot", "language", "mpc", "tracker", "camera", "perception"}) {
    const std::string k = kind;
    registry.add({{"node", k},
                  "the " + k + " participant (Fast DDS) of a multi-process episode",
                  [k](const std::vector<std::string>& a) { return node(k, a); }});
  }
}

}  // namespace narrate::cli
