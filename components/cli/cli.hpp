#pragma once
// The `narrate` command line: a registry of subcommands, a small typed argument parser, and the
// exit-code contract (0 ok, 1 task failed, 2 bad input).

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace narrate::runner {
struct RunOptions;
}
namespace narrate::language {
class LlmBackend;
}

namespace narrate::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitTaskFailed = 1;
inline constexpr int kExitBadInput = 2;

/// Bad command-line usage; the message is printed with the command's usage (exit code 2).
struct UsageError {
  std::string message;
};

/// Parses one subcommand's arguments: positionals, `--name VALUE` / `--name=VALUE`, flags.
class ArgParser {
 public:
  ArgParser(std::string command, std::string summary);

  void positional(const std::string& name, const std::string& help, std::string* out,
                  bool required = true);
  /// One or more positionals after the single ones, shown as "NAME..." (at least one given).
  void positionals(const std::string& name, const std::string& help, std::vector<std::string>* out);
  void option(const std::string& name, const std::string& metavar, const std::string& help,
              std::string* out);
  void option(const std::string& name, const std::string& metavar, const std::string& help,
              int* out);
  void option(const std::string& name, const std::string& metavar, const std::string& help,
              double* out);
  /// An option that may be given several times; each value is appended.
  void repeated(const std::string& name, const std::string& metavar, const std::string& help,
                std::vector<std::string>* out);
  void flag(const std::string& name, const std::string& help, bool* out);
  /// Marks an option as required (checked by parse()).
  void require(const std::string& name);

  /// Returns false when --help was printed (the caller exits 0); throws UsageError.
  bool parse(const std::vector<std::string>& args);
  std::string usage() const;
  bool given(const std::string& name) const;

 private:
  struct Spec {
    std::string name, metavar, help;
    std::function<void(const std::string&)> set;
    bool is_flag = false;
    bool required = false;
    bool seen = false;
  };
  struct Positional {
    std::string name, help;
    std::string* out;
    bool required;
  };
  Spec* find(const std::string& name);

  std::string command_, summary_;
  std::vector<Spec> options_;
  std::vector<Positional> positionals_;
  Positional rest_{"", "", nullptr, false};
  std::vector<std::string>* rest_out_ = nullptr;
};

/// A subcommand: `words` like {"od", "check"}; `run` gets the arguments after the words.
struct Command {
  std::vector<std::string> words;
  std::string summary;
  std::function<int(const std::vector<std::string>&)> run;
};

/// All subcommands of the binary.
class Registry {
 public:
  void add(Command command) { commands_.push_back(std::move(command)); }
  const std::vector<Command>& commands() const { return commands_; }

 private:
  std::vector<Command> commands_;
};

// Each group registers its commands (one file per group).
void register_general_commands(Registry& registry);
void register_od_commands(Registry& registry);
void register_mpc_commands(Registry& registry);
void register_sim_commands(Registry& registry);
void register_run_commands(Registry& registry);
void register_bench_commands(Registry& registry);
void register_node_commands(Registry& registry);  // narrate node

/// The language flags `narrate run` and `narrate node language` share (--plan, --llm, ...).
struct LanguageFlags {
  std::string plan, llm = "offline", model, base_url, key_env, cassette, record;
  int attempts = 2;
  std::vector<std::string> feedback;
  bool vision = false;
  void add(ArgParser& p);
  /// Checks --attempts and --feedback into `o`, then loads the plan file into `o`, or makes the
  /// backend and points `o.llm` at it (the backend must outlive the run).
  std::unique_ptr<language::LlmBackend> apply(runner::RunOptions& o) const;
};

/// The perception flags `narrate run` and `narrate bench` share (--perception, --scene, ...).
struct PerceptionFlags {
  bool perception = false;
  std::string scene;  ///< "" (default), "estimated", "ground_truth"
  std::vector<std::string> calibrations;
  double stale_after = 0.5;
  void add(ArgParser& p);
  /// Checks the flags into `o.perception`: --scene estimated needs --perception.
  void apply(runner::RunOptions& o) const;
};
void register_launch_commands(Registry& registry);  // launch_commands.cpp

/// Prints JSON-ready numbers: non-finite values become null.
std::string json_number(double v);

/// An integer from the environment (`fallback` when unset or empty); UsageError when not one.
int env_int(const char* name, int fallback);
/// A string from the environment (`fallback` when unset or empty).
std::string env_string(const char* name, const std::string& fallback);
/// The DDS domain of a command: `flag` when given (>= 0), else NARRATE_DOMAIN, else 0;
/// UsageError outside 0 .. 232.
int dds_domain(int flag);
/// UsageError unless `partition` is a plain DDS partition name (no wildcard; "": the default
/// partition, ROS 2's).
void check_partition(const std::string& partition);

/// Ctrl-C and SIGTERM from now on set interrupted() instead of ending the process (a command that
/// must finish what it writes, or stop cleanly); the process's one handler (narrate::StopSignal).
void stop_on_signals();
bool interrupted();

void register_topic_commands(Registry& registry);  // narrate topic list|echo
void register_bag_commands(Registry& registry);    // narrate bag record|info|play
void register_viz_commands(Registry& registry);    // narrate viz

void register_perception_commands(Registry& registry);  // narrate perception ...

}  // namespace narrate::cli
