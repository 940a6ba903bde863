// narrate launch: starts the participants a launch file lists, each as its own `narrate node`
// process, and supervises them (components/launch).

#include <filesystem>
#include <iostream>

#include "cli.hpp"
#include "narrate/core/error.hpp"
#include "narrate/launch/launch.hpp"

namespace narrate::cli {
namespace {

// A shell-like rendering of an argv, for --dry-run and the start-up message.
std::string quoted(const std::vector<std::string>& argv) {
  std::string out;
  for (const std::string& a : argv) {
    const bool plain = !a.empty() && a.find_first_of(" \t\n'\"\\$`*?;&|<>()") == std::string::npos;
    out += (out.empty() ? "" : " ");
    if (plain) {
      out += a;
    } else {
      out += "'";
      for (char c : a) out += (c == '\'') ? std::string("'\\''") : std::string(1, c);
      out += "'";
    }
  }
  return out;
}

int launch(const std::vector<std::string>& args) {
  std::string path, partition;
  int seed = -1, domain = -1;
  double grace = 3.0;
  bool as_json = false, dry_run = false;
  ArgParser p("launch",
              "Starts the participants listed in a launch file (YAML), each as its own\n"
              "`narrate node` process with the same --seed, --domain and --partition, and\n"
              "forwards their output line by line as \"[name] LINE\". Ctrl-C stops them all\n"
              "(SIGINT, then SIGKILL after the grace period). The launch ends when the episode\n"
              "node exits (its exit code is the launch's) or when another node dies first\n"
              "(exit 3, naming it; 2 if it rejected its flags). The last line on stderr says\n"
              "how the episode ended and how the participants stopped.\n"
              "Shipped files: components/launch/stack.yaml, steak.yaml.");
  p.positional("FILE", "the launch file", &path);
  p.option("--seed", "S", "seed of every participant (default: the file's seed, else 1)", &seed);
  p.option("--domain", "N",
           "DDS domain id (default: NARRATE_DOMAIN, else the file's domain, else 0)", &domain);
  p.option("--partition", "NAME",
           "DDS partition (default: NARRATE_PARTITION, else the file's, else a unique one)",
           &partition);
  p.flag("--json", "the episode node's verdict JSON is the last stdout line, unprefixed", &as_json);
  p.option("--grace", "SECONDS", "how long a node may take to stop after SIGINT (default 3)",
           &grace);
  p.flag("--dry-run", "print each node's command line and exit", &dry_run);
  if (!p.parse(args)) return kExitOk;
  if (!(grace >= 0.0 && grace <= 600.0)) throw UsageError{"--grace: expected 0 to 600 seconds"};

  const launch::LaunchFile file = launch::load_launch_file(path);
  launch::LaunchOverrides overrides;
  overrides.json = as_json;
  if (p.given("--seed")) {
    if (seed < 0) throw UsageError{"--seed: expected a non-negative integer"};
    overrides.seed = seed;
  }
  if (p.given("--domain")) overrides.domain = domain;
  if (p.given("--partition")) overrides.partition = partition;
  const launch::LaunchSettings settings = launch::resolve_settings(file, overrides);

  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  const std::vector<launch::ProcessSpec> processes = launch::launch_processes(file, settings, self);
  if (dry_run) {
    for (const launch::ProcessSpec& proc : processes)
      std::cout << proc.name << (proc.episode ? " (episode)" : "") << ": " << quoted(proc.argv)
                << "\n";
    return kExitOk;
  }

  std::cerr << "[launch] " << file.path << ": " << processes.size() << " nodes, domain "
            << settings.domain << ", partition " << settings.partition << ", seed " << settings.seed
            << "\n";
  launch::SupervisorOptions options;
  options.json = true;  // the episode node's verdict says how it ended (the last line below)
  options.print_verdict = as_json;
  options.stop_grace_s = grace;
  launch::Supervisor supervisor(processes, options);
  const launch::StopOnSignals signals(supervisor);
  const launch::LaunchOutcome outcome = supervisor.run();
  std::cerr << "[launch] " << launch::describe_outcome(outcome) << std::endl;
  return outcome.exit_code;
}

}  // namespace

void register_launch_commands(Registry& registry) {
  registry.add(
      {{"launch"}, "start the participants of a launch file as separate processes", launch});
}

}  // namespace narrate::cli
