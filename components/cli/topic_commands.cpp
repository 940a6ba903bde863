// narrate topic list|echo: what a running system's domain carries, seen from outside.

#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "narrate/introspect/introspect.hpp"
#include "narrate/nodes/topics.hpp"

namespace narrate::cli {
namespace {

std::string joined(const std::set<std::string>& s) {
  std::string out;
  for (const auto& x : s) out += (out.empty() ? "" : ", ") + (x.empty() ? "\"\"" : x);
  return out.empty() ? "-" : out;
}

int topic_list(const std::vector<std::string>& args) {
  int domain = -1;
  std::string partition;
  double wait = 2.0;
  bool as_json = false;
  ArgParser p("topic list",
              "Joins the DDS domain, listens to discovery for a while and lists every topic seen:\n"
              "its type, partitions, and the participants that write and read it (any DDS\n"
              "application's, not only this product's). `narrate launch` makes a partition per\n"
              "launch: this is where to find it.");
  p.option("--domain", "N", "DDS domain id (default: NARRATE_DOMAIN or 0)", &domain);
  p.option("--partition", "NAME", "only endpoints in this partition (default: every one)",
           &partition);
  p.option("--wait", "S", "seconds to listen to discovery (default 2)", &wait);
  p.flag("--json", "print one JSON array of {name, type, partitions, writers, readers}", &as_json);
  if (!p.parse(args)) return kExitOk;
  domain = dds_domain(domain);
  if (!(wait > 0.0 && wait <= 600.0)) throw UsageError{"--wait must be > 0 and <= 600 seconds"};
  const auto topics = introspect::discover_topics({domain, partition}, wait);
  if (as_json) {
    nlohmann::json a = nlohmann::json::array();
    for (const auto& t : topics)
      a.push_back({{"name", t.name},
                   {"type", t.type},
                   {"wire_name", t.wire_name},
                   {"wire_type", t.wire_type},
                   {"partitions", t.partitions},
                   {"writers", t.writers},
                   {"readers", t.readers}});
    std::cout << a.dump() << "\n";
    return kExitOk;
  }
  if (topics.empty()) {
    std::cout << "no topics seen in domain " << domain
              << (partition.empty() ? "" : ", partition " + partition) << " within " << wait
              << " s\n";
    return kExitOk;
  }
  for (const auto& t : topics)
    std::cout << t.name << "  [" << t.type << "]\n    partitions: " << joined(t.partitions)
              << "\n    writers: " << joined(t.writers) << "\n    readers: " << joined(t.readers)
              << "\n";
  return kExitOk;
}

int topic_echo(const std::vector<std::string>& args) {
  std::string topic, partition = env_string("NARRATE_PARTITION", "narrate");
  int domain = -1, count = 0;
  double timeout = 0.0;
  std::string known;
  for (const auto& t : nodes::run_topics()) known += "\n  " + t.name + "  " + t.about;
  ArgParser p("topic echo",
              "Prints the samples of a run topic as they come, one JSON object per line\n"
              "(latched and event topics start with what they hold). Topics:" +
                  known);
  p.positional("TOPIC", "the topic, e.g. /language/plan", &topic);
  p.option("--domain", "N", "DDS domain id (default: NARRATE_DOMAIN or 0)", &domain);
  p.option("--partition", "NAME",
           "the run's partition (default: NARRATE_PARTITION or \"narrate\"; `narrate topic list` "
           "shows them)",
           &partition);
  p.option("--count", "N", "stop after N samples (default: Ctrl-C)", &count);
  p.option("--timeout", "S", "stop after S seconds without a sample (default: never)", &timeout);
  if (!p.parse(args)) return kExitOk;
  domain = dds_domain(domain);
  check_partition(partition);
  if (count < 0) throw UsageError{"--count must be >= 0"};
  if (timeout < 0.0) throw UsageError{"--timeout must be >= 0"};
  stop_on_signals();
  introspect::echo_topic(
      {domain, partition}, topic, count, timeout,
      [](const std::string& line) { std::cout << line << "\n"
                                              << std::flush; },
      [] { return interrupted(); });
  return kExitOk;
}

}  // namespace

void register_topic_commands(Registry& registry) {
  registry.add(
      {{"topic", "list"}, "list the topics of a DDS domain and who writes them", topic_list});
  registry.add({{"topic", "echo"}, "print a run topic's samples as JSON lines", topic_echo});
}

}  // namespace narrate::cli
