#pragma once
// The multi-process launcher: launch files (YAML) that list the DDS participants of a run, the
// `narrate node ...` command each one becomes, and the Supervisor that runs a set of processes,
// forwards their logs line by line and stops them all together — narrate's one process spawner
// (the participants of `narrate launch`, the episodes of `narrate bench`).
//
// The Supervisor knows nothing about narrate: it runs arbitrary argv lists, so it is tested with
// /bin/sh children. Only launch_processes() knows how a node becomes a `narrate node` command,
// and only describe_outcome() reads a verdict.

#include <sys/types.h>

#include <csignal>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "narrate/stop_signal/stop_signal.hpp"

namespace narrate::launch {

/// The exit code of a launch that a node other than the episode node ended by dying, or that
/// could not start a node (the same code as the sim node's "a participant vanished").
inline constexpr int kExitNodeFailed = 3;
/// A node's exit code for bad input; a launch ended by such a node exits with it too.
inline constexpr int kExitBadInput = 2;

/// Highest DDS domain id whose RTPS ports fit in 16 bits with the default port mapping.
inline constexpr int kMaxDomain = 232;

// ---------------------------------------------------------------------------------------------
// Launch files

/// The kinds of participant `narrate node` can start.
enum class NodeKind { Sim, Robot, Language, Mpc, Tracker, Camera, Perception };

/// "sim", "robot", "language", "mpc", "tracker", "camera", "perception".
std::string_view to_string(NodeKind kind);
/// The kind named `name`, or nullopt.
std::optional<NodeKind> parse_node_kind(std::string_view name);

/// One entry of a launch file's `nodes`: a participant to start.
struct NodeSpec {
  std::string name;               ///< unique in the file; the log prefix "[name] "
  NodeKind kind = NodeKind::Sim;  ///< which `narrate node` it is
  std::vector<std::string> args;  ///< the node's own flags (never --seed/--domain/--partition)
  bool episode = false;           ///< its exit ends the launch; its verdict is the launch's
  int line = 0;                   ///< 1-based line of the entry in the file (for messages)
};

/// A parsed and validated launch file.
struct LaunchFile {
  std::string path;           ///< where it was read from (or the origin given to the parser)
  std::optional<int> domain;  ///< `domain:`; absent = env NARRATE_DOMAIN, else 0
  std::optional<std::string> partition;  ///< `partition:`; absent or "auto" = unique per launch
  std::optional<int> seed;               ///< `seed:`; absent = 1
  std::vector<NodeSpec> nodes;           ///< in file order; exactly one has episode = true

  /// The node whose exit ends the launch.
  const NodeSpec& episode_node() const;
};

/// Parses launch-file text; `origin` names it in messages. Throws InputError ("ORIGIN:LINE:COL:
/// KEY: problem") for bad YAML, unknown keys, missing or duplicate names, unknown node kinds,
/// wrong types, or not exactly one episode node.
LaunchFile parse_launch_yaml(const std::string& text, const std::string& origin);
/// Reads and parses a launch file; throws InputError (also when it cannot be read).
LaunchFile load_launch_file(const std::string& path);

/// Settings given on the command line; each wins over the environment and the file.
struct LaunchOverrides {
  std::optional<int> seed;
  std::optional<int> domain;
  std::optional<std::string> partition;
  bool json = false;  ///< the episode node's verdict is the launch's last stdout line
};

/// The settings every participant of one launch shares.
struct LaunchSettings {
  int domain = 0;
  std::string partition;  ///< never "auto": that is resolved to a unique name
  int seed = 1;
  bool json = false;
};

/// Resolves domain (flag > NARRATE_DOMAIN > file > 0), partition (flag > NARRATE_PARTITION >
/// file > "auto") and seed (flag > file > 1); throws InputError for a bad value (naming where it
/// came from).
LaunchSettings resolve_settings(const LaunchFile& file, const LaunchOverrides& overrides);

/// A partition name no other launch uses: "narrate-<host>-<pid>-<nonce>".
std::string unique_partition();

/// Throws InputError unless `partition` is a usable literal DDS partition name (letters, digits,
/// `_ . - /`; no wildcards, which would match other runs' partitions; "" is DDS's default
/// partition, the one ROS 2 nodes are in). `what` names the source.
void check_partition(const std::string& partition, const std::string& what);
/// Throws InputError unless 0 <= domain <= kMaxDomain. `what` names the source.
void check_domain(long domain, const std::string& what);

/// The arguments of `narrate` that start `node`: {"node", KIND, ARGS..., "--seed", S}. The same
/// list is what docker/compose.yaml runs (domain and partition come from its environment).
std::vector<std::string> node_arguments(const NodeSpec& node, int seed);

// ---------------------------------------------------------------------------------------------
// Supervisor

/// One process the Supervisor runs.
struct ProcessSpec {
  std::string name;               ///< log prefix "[name] "
  std::vector<std::string> argv;  ///< argv[0] is the executable's path (no PATH lookup)
  /// Its exit ends the run. A run has exactly one episode process (a launch) or none (a batch:
  /// every process is an independent job).
  bool episode = false;
};

/// Every participant of `file` as a process of `exe` (the narrate binary):
/// `exe node KIND ARGS... --seed S --domain D --partition P`, and `--json` for the episode node
/// (unless ARGS have it): the launch reads its verdict to say how the episode ended.
std::vector<ProcessSpec> launch_processes(const LaunchFile& file, const LaunchSettings& settings,
                                          const std::string& exe);

/// How one process ended.
struct ProcessExit {
  std::string name;
  pid_t pid = -1;
  bool exited = false;  ///< true: exit(code); false: killed by `signal`
  int code = 0;
  int signal = 0;
  bool episode = false;                ///< it was the episode process
  bool interrupted = false;            ///< the Supervisor had sent it SIGINT (stopping the run)
  bool forced = false;                 ///< the Supervisor had sent its group SIGKILL
  double wall_s = 0.0;                 ///< from its start to its reaping
  std::optional<std::string> verdict;  ///< with json: its last stdout line that is a JSON object
  /// "exited with status 3" or "was killed by signal 9 (Killed)".
  std::string describe() const;
  /// It stopped as it should, without SIGKILL: exited with status 0 (the episode process: with
  /// any status, which is its verdict's), or ended of the SIGINT the Supervisor sent it.
  bool clean() const;
};

/// How the Supervisor behaves and where the forwarded lines go.
struct SupervisorOptions {
  /// The last stdout line of the episode process (of every job, in a batch) that is a JSON
  /// object is its verdict: kept (ProcessExit::verdict), not forwarded with its prefix.
  bool json = false;
  /// With json, a launch writes the episode's verdict unprefixed as its very last stdout line.
  bool print_verdict = true;
  /// After SIGINT, how long a process may take to exit before its group gets SIGKILL.
  double stop_grace_s = 3.0;
  /// A batch starts its jobs in order, at most this many at a time (0: all at once); a launch
  /// always starts every process at once (participants wait for each other).
  int max_running = 0;
  /// Receives each stdout line (no newline); default: std::cout, flushed per line.
  std::function<void(const std::string&)> out;
  /// The prefix of the Supervisor's own messages: "[launch] got SIGINT; ...".
  std::string tag = "launch";
  /// Receives each stderr line and the launcher's own messages; default: std::cerr.
  std::function<void(const std::string&)> err;
  /// Told of every process as it is reaped, after its last lines were forwarded; on run()'s
  /// thread. May be empty.
  std::function<void(const ProcessExit&)> on_exit;
};

/// What ended a run, and its exit code.
struct LaunchOutcome {
  /// Why the run ended.
  enum class Cause {
    EpisodeEnded,  ///< the episode process exited; exit_code is its code (128 + signal if killed)
    NodeFailed,    ///< another process exited non-zero or by a signal first; kExitNodeFailed
                   ///< (kExitBadInput when it exited with kExitBadInput)
    Interrupted,   ///< request_stop()/SIGINT/SIGTERM; 128 + the signal
    StartFailed,   ///< a process could not be spawned; kExitNodeFailed
    BatchDone,     ///< a batch: every job ended, whatever its status; 0
  };
  Cause cause = Cause::EpisodeEnded;
  int exit_code = 0;
  std::string node;                    ///< the process that ended the run ("" when interrupted)
  std::string message;                 ///< one line for a person (also written to `err`)
  std::optional<std::string> verdict;  ///< with json: the episode process's verdict
  std::vector<ProcessExit> exits;      ///< every process that was started, reaped
};

/// How a launch ended, in plain words for its last line: "episode succeeded: stack, seed 1,
/// 15.6 s sim time; 4 participants stopped cleanly", the failure and why, or which participant
/// ended it and how. Reads the verdict (task, seed, success, time_s, reasons) when there is one.
std::string describe_outcome(const LaunchOutcome& outcome);

/// The one process spawner of narrate (narrate launch, narrate bench): runs a set of processes,
/// each in its own process group with stdin from /dev/null and stdout/stderr through pipes,
/// forwarded line by line as "[name] LINE".
///
/// A launch (one episode process) starts every process at once and ends when the episode exits
/// (the others get SIGINT), when another process dies with a non-zero status or a signal (all
/// get SIGINT; the run fails naming it), or on request_stop(). A batch (no episode process)
/// starts its jobs max_running at a time and ends when all have exited, whatever their status,
/// or on request_stop() (the running jobs get SIGINT, no more start). Whoever has not exited
/// stop_grace_s after its SIGINT gets SIGKILL. Every child is reaped before run() returns, and
/// its whole process group is killed, so nothing is left behind.
class Supervisor {
 public:
  /// Throws std::invalid_argument unless at most one spec is the episode, every argv is
  /// non-empty and max_running >= 0.
  Supervisor(std::vector<ProcessSpec> processes, SupervisorOptions options);
  ~Supervisor();
  Supervisor(const Supervisor&) = delete;
  Supervisor& operator=(const Supervisor&) = delete;

  /// Starts the processes and supervises them until the run ends; call once.
  LaunchOutcome run();

  /// Makes run() stop everyone as if the launcher got `signo` (a second request kills at once).
  /// Async-signal-safe and callable from any thread, before or during run().
  void request_stop(int signo = SIGINT) noexcept;

 private:
  std::vector<ProcessSpec> processes_;
  SupervisorOptions options_;
  int wake_read_ = -1, wake_write_ = -1;  // self-pipe: request_stop() -> run()'s poll()
  std::vector<pid_t> live_;               // started and not yet reaped (for the destructor)
};

/// For its lifetime hands SIGINT and SIGTERM (the process's one handler, narrate::StopSignal) to
/// `supervisor.request_stop()` and ignores SIGPIPE (a closed stdout must not kill the launcher
/// before it has stopped its children); restores SIGPIPE's disposition when destroyed. One at a
/// time per process; must not outlive the supervisor (declare it after the Supervisor).
class StopOnSignals {
 public:
  explicit StopOnSignals(Supervisor& supervisor);
  ~StopOnSignals();
  StopOnSignals(const StopOnSignals&) = delete;
  StopOnSignals& operator=(const StopOnSignals&) = delete;

 private:
  StopSignal::Forward forward_;
  struct sigaction old_pipe_ {};
};

}  // namespace narrate::launch
