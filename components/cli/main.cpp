// `narrate`: one binary, subcommands with ROS 2-like habits.

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <cstdlib>
#include <iostream>

#include "cli.hpp"
#include "narrate/core/error.hpp"

namespace {

using narrate::cli::Command;
using narrate::cli::Registry;

// Takes --log-level out of the arguments wherever it appears; returns "" when absent.
std::string take_log_level(std::vector<std::string>& args) {
  std::string level;
  for (std::size_t i = 0; i < args.size();) {
    if (args[i] == "--log-level" && i + 1 < args.size()) {
      level = args[i + 1];
      args.erase(args.begin() + static_cast<long>(i), args.begin() + static_cast<long>(i) + 2);
    } else if (args[i].rfind("--log-level=", 0) == 0) {
      level = args[i].substr(12);
      args.erase(args.begin() + static_cast<long>(i));
    } else {
      ++i;
    }
  }
  return level;
}

bool configure_logging(std::string level) {
  if (level.empty()) {
    const char* env = std::getenv("NARRATE_LOG");
    level = env ? env : "warn";
  }
  const auto parsed = spdlog::level::from_str(level);
  if (parsed == spdlog::level::off && level != "off") {
    std::cerr << "narrate: unknown log level \"" << level
              << "\" (trace, debug, info, warn, error, critical, off)\n";
    return false;
  }
  // Logs go to stderr so that stdout stays machine-readable.
  auto logger = spdlog::stderr_color_mt("narrate");
  logger->set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
  spdlog::set_default_logger(logger);
  spdlog::set_level(parsed);
  return true;
}

void print_overview(const Registry& registry, const std::vector<std::string>& prefix) {
  std::cout << "usage: narrate " << (prefix.empty() ? "" : "");
  for (const auto& w : prefix) std::cout << w << " ";
  std::cout << "<command> [options]   (every command takes --help)\n\n"
               "NARRATE: natural language in, safe optimal robot motion out.\n\ncommands:\n";
  for (const Command& c : registry.commands()) {
    if (c.words.size() < prefix.size() ||
        !std::equal(prefix.begin(), prefix.end(), c.words.begin()))
      continue;
    std::string name;
    for (const auto& w : c.words) name += (name.empty() ? "" : " ") + w;
    std::cout << "  " << name << std::string(name.size() < 20 ? 20 - name.size() : 1, ' ')
              << c.summary << "\n";
  }
  std::cout << "\nglobal options:\n  --log-level LEVEL   trace, debug, info, warn, error, off "
               "(or NARRATE_LOG)\n\nexit codes: 0 ok, 1 task failed, 2 bad input\n";
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  const std::string level = take_log_level(args);
  if (!configure_logging(level)) return narrate::cli::kExitBadInput;

  Registry registry;
  narrate::cli::register_general_commands(registry);
  narrate::cli::register_od_commands(registry);
  narrate::cli::register_mpc_commands(registry);
  narrate::cli::register_sim_commands(registry);
  narrate::cli::register_run_commands(registry);
  narrate::cli::register_bench_commands(registry);
  narrate::cli::register_node_commands(registry);
  narrate::cli::register_launch_commands(registry);
  narrate::cli::register_topic_commands(registry);
  narrate::cli::register_bag_commands(registry);
  narrate::cli::register_viz_commands(registry);
  narrate::cli::register_perception_commands(registry);

  if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    print_overview(registry, {});
    return args.empty() ? narrate::cli::kExitBadInput : narrate::cli::kExitOk;
  }

  // The longest run of words that names a command.
  const Command* best = nullptr;
  for (const Command& c : registry.commands()) {
    if (c.words.size() > args.size()) continue;
    if (!std::equal(c.words.begin(), c.words.end(), args.begin())) continue;
    if (!best || c.words.size() > best->words.size()) best = &c;
  }
  if (!best) {
    // A group name alone ("narrate od") or with --help lists its commands.
    bool is_group = false;
    for (const Command& c : registry.commands()) is_group = is_group || c.words[0] == args[0];
    if (is_group) {
      print_overview(registry, {args[0]});
      const bool help = args.size() > 1 && (args[1] == "--help" || args[1] == "-h");
      if (!help && args.size() > 1)
        std::cerr << "narrate: unknown command \"" << args[0] << " " << args[1] << "\"\n";
      return help ? narrate::cli::kExitOk : narrate::cli::kExitBadInput;
    }
    std::cerr << "narrate: unknown command \"" << args[0] << "\" (see narrate --help)\n";
    return narrate::cli::kExitBadInput;
  }
  const std::vector<std::string> rest(args.begin() + static_cast<long>(best->words.size()),
                                      args.end());
  try {
    return best->run(rest);
  } catch (const narrate::cli::UsageError& e) {
    std::string name;
    for (const auto& w : best->words) name += (name.empty() ? "" : " ") + w;
    std::cerr << "narrate " << name << ": " << e.message << "\n(see narrate " << name
              << " --help)\n";
    return narrate::cli::kExitBadInput;
  } catch (const narrate::InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return narrate::cli::kExitBadInput;
  } catch (const std::exception& e) {
    spdlog::critical("internal error: {}", e.what());
    return 3;
  }
}
