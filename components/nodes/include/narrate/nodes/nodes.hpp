#pragma once
// The DDS participants of an episode: each runs one part of the pipeline in its own process
// with its own DomainParticipant, in lockstep on the simulator's ticks (DESIGN §3), on the
// same libraries and in the same order as the in-process run, so both give the same motion.
//
// Per physics tick k the simulator publishes /robot/state (and at MPC ticks /robot/state/mpc_tick,
// /scene/ground_truth and /clock); at MPC ticks the language participant decides
// (/episode/status, then /episode/decision, a new formulation's answer on /language/formulation),
// the MPC participant compiles it (the one compiler over DDS) and plans (/mpc/trajectory); the
// tracker participant answers every tick with /tracker/command. Step k takes the answer to the
// state of tick k - 1 (runner::command_tick_of_step), so the simulator steps while the tracker
// answers, and does not step past a tick until that answer has come. The two 1 kHz streams are
// best effort: a late command makes the simulator send the states it may answer again, and the
// tracker answers a repeated state with the command it already computed.

#include <string>

#include "narrate/runner/in_process.hpp"

namespace narrate::nodes {

/// The simulator as the real arm it stands in for (`narrate node sim --hardware`): it steps on
/// the wall clock whether or not a command came, and a link between it and the tracker may
/// delay, jitter and lose commands.
struct HardwareOptions {
  bool enabled = false;
  double latency_ms = 0.0;  ///< added to every command on its way to the arm
  double jitter_ms = 0.0;   ///< uniformly +- this much on top of the latency
  double loss = 0.0;        ///< share of commands lost on the way, 0 .. 1
  /// Cycles in a row without a new command before the reflex stop (Franka's
  /// communication_constraints_violation comes after 20). Lockstep runs take the default as the
  /// number of commands in a row that do not fit the arms before the tracker is taken as gone.
  int max_missed = 20;
};

/// Where the participants meet and how long they wait.
struct NodeOptions {
  int domain = 0;
  std::string partition = "narrate";
  /// A wait for a peer's sample gives up after this long even when the peer looks alive (a
  /// hang guard; a vanished peer is noticed through liveliness within 0.45 s).
  double wait_timeout_s = 600.0;
  /// How long the simulator waits for every participant to join before the first tick.
  double join_timeout_s = 30.0;
  /// Fault injection (tests, NARRATE_DDS_DROP_EVERY): the 1 kHz streams lose every Nth sample.
  int drop_stream_every = 0;
  /// The language and MPC participants plan on /scene/estimated (perception's) instead of
  /// /scene/ground_truth.
  bool scene_estimated = false;
  HardwareOptions hardware;  ///< the simulator's; the others learn it from /robot/cell
};

/// A camera participant: which camera, where its frames come from and how often.
struct CameraOptions {
  std::string name = "front";
  /// "sim" (rendered in lockstep with the simulator), "v4l2:/dev/videoN" (OpenCV, colour only)
  /// or "dir:PATH" (a recorded sequence, played in wall time).
  std::string source = "sim";
  /// Frames per second: sim time for "sim" (1 / rate a multiple of the MPC period), wall time
  /// otherwise.
  double rate_hz = 10.0;
  std::string camera_info;  ///< v4l2: the camera's CameraInfo JSON file (required)
};

/// Exit codes of the participants (the simulator's is the episode's).
constexpr int kNodeOk = 0, kNodeTaskFailed = 1, kNodeBadInput = 2, kNodeVanished = 3;

/// The simulator and the judge; runs the episode and, with `json`, prints the verdict object
/// as the last stdout line. Progress lines go to `options.progress`.
int run_sim_node(const runner::RunOptions& options, const NodeOptions& node, bool json);
/// A robot participant in the simulator's place: `driver` "mock" (runner::MockCell: the task's
/// arms moving by their own rigid-body dynamics, no objects, no judge; success = the plan
/// finished in time). Lockstep, or on its own clock with `node.hardware`. Throws InputError for
/// another driver.
int run_robot_node(const runner::RunOptions& options, const NodeOptions& node, bool json,
                   const std::string& driver);
/// The executive with the Task Planner and the Optimization Designer (or a plan file).
int run_language_node(const runner::RunOptions& options, const NodeOptions& node);
/// The Trajectory Generator.
int run_mpc_node(const runner::RunOptions& options, const NodeOptions& node);
/// The Trajectory Trackers of every arm.
int run_tracker_node(const runner::RunOptions& options, const NodeOptions& node);
/// One camera: /camera/NAME/color/image_raw, .../aligned_depth_to_color/image_raw and
/// .../color/camera_info. Throws InputError for a bad source, rate or file.
int run_camera_node(const runner::RunOptions& options, const NodeOptions& node,
                    const CameraOptions& camera);
/// Perception: every camera of `options.perception` in, /scene/estimated at every MPC tick,
/// /perception/markers and /perception/points at frame ticks.
int run_perception_node(const runner::RunOptions& options, const NodeOptions& node);

}  // namespace narrate::nodes
