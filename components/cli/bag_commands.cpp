// narrate bag record|info|play: a run's traffic kept in a file and written again.

#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli.hpp"
#include "narrate/introspect/introspect.hpp"

namespace narrate::cli {
namespace {

std::vector<std::string> split_topics(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream ss(list);
  for (std::string t; std::getline(ss, t, ',');)
    if (!t.empty()) out.push_back(t);
  return out;
}

introspect::Where where_of(int domain, const std::string& partition) {
  check_partition(partition);
  return {dds_domain(domain), partition};
}

introspect::BagStorage storage_of(const std::string& name) {
  if (name == "mcap") return introspect::BagStorage::Mcap;
  if (name == "sqlite3") return introspect::BagStorage::Sqlite3;
  throw UsageError{"--storage must be mcap or sqlite3, not \"" + name + "\""};
}

int bag_record(const std::vector<std::string>& args) {
  std::string path, topics, partition = env_string("NARRATE_PARTITION", "narrate"),
                            storage = "mcap";
  int domain = -1, count = 0;
  double duration = 0.0;
  ArgParser p("bag record",
              "Records the run topics' samples (the serialized bytes that travel, with the time\n"
              "each came) into a new bag, until Ctrl-C, --duration or --count: an MCAP file\n"
              "(ROS 2 profile, zstd) or, with --storage sqlite3, a rosbag2 bag directory. What\n"
              "came is on disk every 0.5 s. Lockstep topics are read reliably.");
  p.positional("PATH", "the bag to create (never overwritten)", &path);
  p.option("--storage", "KIND", "mcap (default: one .mcap file) or sqlite3 (rosbag2 directory)",
           &storage);
  p.option("--topics", "LIST", "comma-separated run topics (default: every one)", &topics);
  p.option("--domain", "N", "DDS domain id (default: NARRATE_DOMAIN or 0)", &domain);
  p.option("--partition", "NAME", "the run's partition (default: NARRATE_PARTITION or \"narrate\")",
           &partition);
  p.option("--duration", "S", "stop after S seconds", &duration);
  p.option("--count", "N", "stop after N samples in all", &count);
  if (!p.parse(args)) return kExitOk;
  if (duration < 0.0) throw UsageError{"--duration must be >= 0"};
  if (count < 0) throw UsageError{"--count must be >= 0"};
  introspect::RecordOptions o;
  o.where = where_of(domain, partition);
  o.topics = split_topics(topics);
  o.duration_s = duration;
  o.count = count;
  o.storage = storage_of(storage);
  stop_on_signals();
  std::cerr << "bag: recording " << (o.topics.empty() ? "every run topic" : topics)
            << " of partition " << o.where.partition << " into " << path << " (" << storage
            << ")\n";
  const long n = introspect::record_bag(path, o, [] { return interrupted(); });
  std::cout << "recorded " << n << " samples into " << path << "\n";
  return kExitOk;
}

nlohmann::json info_json(const introspect::BagInfo& b) {
  nlohmann::json topics = nlohmann::json::array();
  for (const auto& t : b.topics)
    topics.push_back({{"name", t.name},
                      {"type", t.type},
                      {"messages", t.messages},
                      {"bytes", t.bytes},
                      {"first_s", t.first_s},
                      {"last_s", t.last_s}});
  return {{"path", b.path},
          {"format", b.format},
          {"compression", b.compression},
          {"chunks", b.chunks},
          {"started", b.started},
          {"domain", b.domain},
          {"partition", b.partition},
          {"version", b.version},
          {"messages", b.messages},
          {"duration_s", b.duration_s},
          {"topics", topics},
          {"problems", b.problems}};
}

void print_info(const introspect::BagInfo& b) {
  std::cout << b.path << ": " << b.format
            << (b.compression.empty() ? "" : ", " + b.compression + " compressed");
  if (!b.started.empty())
    std::cout << ", recorded " << b.started << ", domain " << b.domain << ", partition "
              << b.partition << " (narrate " << b.version << ")";
  std::cout << "\n"
            << b.messages << " samples over " << std::fixed << std::setprecision(3) << b.duration_s
            << " s\n";
  for (const auto& t : b.topics)
    std::cout << "  " << std::left << std::setw(24) << t.name << std::right << std::setw(8)
              << t.messages << " samples " << std::setw(10) << t.bytes << " bytes  [" << t.type
              << "]\n";
  for (const auto& problem : b.problems) std::cout << "damaged: " << problem << "\n";
}

int bag_info(const std::vector<std::string>& args) {
  std::string path;
  bool as_json = false;
  ArgParser p("bag info",
              "What a bag holds (MCAP, rosbag2 sqlite3 or mcap, or a first narrate bag): its\n"
              "format, when and where it was recorded, per topic the samples, bytes and the span\n"
              "of their arrival, and where a damaged one fails (exit code 1; the counts are then\n"
              "of what is intact).");
  p.positional("PATH", "the bag (a file, or a rosbag2 directory)", &path);
  p.flag("--json", "print one JSON object", &as_json);
  if (!p.parse(args)) return kExitOk;
  const introspect::BagInfo b = introspect::bag_info(path);
  if (as_json)
    std::cout << info_json(b).dump() << "\n";
  else
    print_info(b);
  return b.problems.empty() ? kExitOk : kExitTaskFailed;
}

int bag_play(const std::vector<std::string>& args) {
  std::string path, topics, partition = env_string("NARRATE_PARTITION", "narrate");
  int domain = -1;
  double rate = 1.0, delay = 1.0;
  ArgParser p("bag play",
              "Writes a bag's samples again, in the order they came, with their spacing\n"
              "(--rate 2: twice as fast; 0: as fast as possible), after --delay seconds for\n"
              "readers to match (volatile topics reach only readers that matched).");
  p.positional("PATH", "the bag (a file, or a rosbag2 directory); of a damaged one, what is intact",
               &path);
  p.option("--topics", "LIST", "comma-separated run topics (default: every one in the bag)",
           &topics);
  p.option("--domain", "N", "DDS domain id (default: NARRATE_DOMAIN or 0)", &domain);
  p.option("--partition", "NAME", "where to write them (default: NARRATE_PARTITION or \"narrate\")",
           &partition);
  p.option("--rate", "R", "speed against the recording (default 1)", &rate);
  p.option("--delay", "S", "seconds to wait for readers first (default 1)", &delay);
  if (!p.parse(args)) return kExitOk;
  if (!(rate >= 0.0)) throw UsageError{"--rate must be >= 0"};
  if (!(delay >= 0.0 && delay <= 600.0)) throw UsageError{"--delay must be 0 to 600 seconds"};
  const introspect::Where w = where_of(domain, partition);
  stop_on_signals();
  const long n = introspect::play_bag(path, w, rate, delay, split_topics(topics),
                                      [] { return interrupted(); });
  std::cout << "played " << n << " samples into partition " << w.partition << "\n";
  return kExitOk;
}

}  // namespace

void register_bag_commands(Registry& registry) {
  registry.add({{"bag", "record"},
                "record a run's topics into a bag (MCAP, or rosbag2 sqlite3)",
                bag_record});
  registry.add({{"bag", "info"}, "what a bag holds", bag_info});
  registry.add({{"bag", "play"}, "write a bag's samples again", bag_play});
}

}  // namespace narrate::cli
