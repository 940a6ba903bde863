// narrate bag record|info|play over DDS: what the recorder reads and how it hands samples to a
// bag's storage (bag_storage.hpp), what a bag holds, and writing its samples again.

#include <chrono>
#include <ctime>
#include <deque>
#include <filesystem>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "any_topic.hpp"
#include "bag_formats.hpp"
#include "narrate/core/error.hpp"
#include "narrate/introspect/introspect.hpp"
#include "narrate/mcap/mcap.hpp"

namespace narrate::introspect {
namespace storage {

std::string offered_qos_yaml(dds::TopicKind kind) {
  // Humble's enum values: history 1 keep last; reliability 1 reliable, 2 best effort;
  // durability 1 transient local, 2 volatile; liveliness 1 automatic. "Infinite" is the
  // largest Duration rosbag2 writes.
  const dds::KindQos q = dds::qos_of(kind, dds::BusOptions{}.liveliness_lease_s);
  const auto duration = [](double s) {
    if (s <= 0) return std::string("\n    sec: 2147483647\n    nsec: 4294967295");
    const auto sec = static_cast<long long>(s);
    return "\n    sec: " + std::to_string(sec) +
           "\n    nsec: " + std::to_string(static_cast<long long>((s - sec) * 1e9 + 0.5));
  };
  std::ostringstream y;
  y << "- history: 1\n  depth: " << q.depth << "\n  reliability: " << (q.reliable ? 1 : 2)
    << "\n  durability: " << (q.transient_local ? 1 : 2) << "\n  deadline:" << duration(0)
    << "\n  lifespan:" << duration(0)
    << "\n  liveliness: 1\n  liveliness_lease_duration:" << duration(q.liveliness_lease_s)
    << "\n  avoid_ros_namespace_conventions: false";
  return y.str();
}

Contents read_bag(const std::string& path) {
  namespace fs = std::filesystem;
  if (!fs::exists(path)) throw InputError("bag " + path + ": no such file or directory");
  if (fs::is_directory(path)) {
    if (!fs::exists(fs::path(path) / "metadata.yaml")) {
      bool has_db3 = false;
      for (const auto& e : fs::directory_iterator(path)) has_db3 |= e.path().extension() == ".db3";
      if (!has_db3)
        throw InputError("bag " + path + ": a directory with neither metadata.yaml nor .db3 files");
    }
    return read_rosbag2(path);
  }
  if (mcap::is_mcap(path)) return read_mcap(path);
  if (sqlite_has_table(path, "meta")) return read_legacy(path);
  if (sqlite_has_table(path, "messages")) return read_rosbag2(path);
  throw InputError("bag " + path + ": neither MCAP nor a rosbag2 or narrate SQLite bag");
}

}  // namespace storage

namespace {

std::vector<const nodes::TopicSpec*> chosen(const std::vector<std::string>& names) {
  std::vector<const nodes::TopicSpec*> out;
  if (names.empty()) {
    for (const auto& t : nodes::run_topics()) out.push_back(&t);
    return out;
  }
  for (const auto& n : names) {
    const nodes::TopicSpec* t = nodes::find_topic(n);
    if (!t) {
      std::string known;
      for (const auto& s : nodes::run_topics()) known += " " + s.name;
      throw InputError("bag: \"" + n + "\" is not a topic of a run; they are:" + known);
    }
    out.push_back(t);
  }
  return out;
}

std::string now_utc() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

// Samples on their way from the middleware's threads to the storage.
class Inbox {
 public:
  explicit Inbox(long limit) : limit_(limit) {}
  /// False once `limit` samples were taken (0: no limit).
  void put(std::size_t topic, std::int64_t ns, std::vector<std::uint8_t> data) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (limit_ > 0 && taken_ >= limit_) return;
    ++taken_;
    queue_.push_back({topic, ns, std::move(data)});
  }
  std::vector<storage::Sample> take() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<storage::Sample> out(std::make_move_iterator(queue_.begin()),
                                     std::make_move_iterator(queue_.end()));
    queue_.clear();
    return out;
  }
  bool full() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return limit_ > 0 && taken_ >= limit_;
  }

 private:
  mutable std::mutex mutex_;
  std::deque<storage::Sample> queue_;
  long limit_, taken_ = 0;
};

std::unique_ptr<storage::Sink> open_sink(const std::string& path, const RecordOptions& options,
                                         const std::vector<storage::Topic>& topics,
                                         const storage::Meta& meta) {
  if (std::filesystem::exists(path))
    throw InputError("bag " + path + ": it exists (a recording never overwrites one)");
  return options.storage == BagStorage::Sqlite3 ? storage::rosbag2_sink(path, topics, meta)
                                                : storage::mcap_sink(path, topics, meta);
}

}  // namespace

long record_bag(const std::string& path, const RecordOptions& options,
                const std::function<bool()>& stop) {
  const auto specs = chosen(options.topics);
  std::vector<storage::Topic> topics;
  for (const auto* t : specs)
    topics.push_back({t->name, t->type, storage::offered_qos_yaml(t->kind)});
  const auto steady0 = std::chrono::steady_clock::now();
  const std::int64_t ns0 = epoch_ns();
  const storage::Meta meta{now_utc(), std::to_string(options.where.domain), options.where.partition,
                           NARRATE_VERSION, ns0};
  auto sink = open_sink(path, options, topics, meta);
  Inbox inbox(options.count);
  dds::BusOptions b;
  b.domain = options.where.domain;
  b.partition = options.where.partition;
  b.name = "narrate_bag_record";
  dds::Bus bus(b);
  std::vector<std::shared_ptr<void>> readers;
  for (std::size_t i = 0; i < specs.size(); ++i) {
    // Every topic as its own readers read it: lockstep ones reliably (nothing lost; with
    // keep-last history a slow recorder never holds a writer back). Stamps: the epoch clock at
    // the start plus the steady clock since, so they never go back.
    readers.push_back(subscribe_any(bus, *specs[i], specs[i]->kind, [&, i](const AnySample& s) {
      const auto since = std::chrono::steady_clock::now() - steady0;
      inbox.put(i, ns0 + std::chrono::duration_cast<std::chrono::nanoseconds>(since).count(),
                s.cdr());
    }));
  }
  long written = 0;
  const auto store = [&] {
    auto batch = inbox.take();
    written += static_cast<long>(batch.size());
    sink->write(std::move(batch));
  };
  // A killed recorder loses at most what came since the last flush (kFlushEvery).
  constexpr auto kPoll = std::chrono::milliseconds(100);
  constexpr int kFlushEvery = 5;
  for (int polls = 1;; ++polls) {
    std::this_thread::sleep_for(kPoll);
    store();
    if (polls % kFlushEvery == 0) sink->flush();
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - steady0).count();
    if (inbox.full() || (options.duration_s > 0 && elapsed >= options.duration_s) ||
        (stop && stop()))
      break;
  }
  readers.clear();  // no sample comes after this
  store();
  sink->close();
  return written;
}

BagInfo bag_info(const std::string& path) {
  const storage::Contents c = storage::read_bag(path);
  BagInfo info;
  info.path = path;
  info.format = c.format;
  info.compression = c.compression;
  info.chunks = c.chunks;
  info.started = c.meta.started;
  info.domain = c.meta.domain;
  info.partition = c.meta.partition;
  info.version = c.meta.version;
  info.problems = c.problems;
  for (const auto& t : c.topics) info.topics.push_back({t.name, t.type, 0, 0, 0, 0});
  std::int64_t first = 0, last = 0;
  for (const storage::Sample& s : c.samples) {
    BagTopic& t = info.topics.at(s.topic);
    const double at = static_cast<double>(s.time_ns - c.meta.start_ns) * 1e-9;
    if (t.messages == 0) t.first_s = at;
    t.last_s = at;
    ++t.messages;
    t.bytes += static_cast<long>(s.data.size());
    if (info.messages == 0) first = s.time_ns;
    last = s.time_ns;
    ++info.messages;
  }
  info.duration_s = static_cast<double>(last - first) * 1e-9;
  return info;
}

long play_bag(const std::string& path, const Where& where, double rate, double delay_s,
              const std::vector<std::string>& topics, const std::function<bool()>& stop) {
  const auto wanted = chosen(topics);
  storage::Contents c = storage::read_bag(path);
  dds::BusOptions b;
  b.domain = where.domain;
  b.partition = where.partition;
  b.name = "narrate_bag_play";
  dds::Bus bus(b);
  std::map<std::size_t, std::unique_ptr<AnyWriter>> writers;  // by the bag's topic index
  for (std::size_t i = 0; i < c.topics.size(); ++i)
    for (const nodes::TopicSpec* w : wanted)
      if (w->name == c.topics[i].name) {
        if (w->type != c.topics[i].type)
          throw InputError("bag " + path + ": " + w->name + " holds " + c.topics[i].type +
                           ", the run's topic is " + w->type);
        writers[i] = make_writer(bus, *w);
      }
  std::this_thread::sleep_for(std::chrono::duration<double>(delay_s));
  const auto t0 = std::chrono::steady_clock::now();
  std::int64_t ns0 = -1;
  long written = 0;
  for (const storage::Sample& s : c.samples) {  // what is intact, in the order it came
    if (stop && stop()) break;
    const auto w = writers.find(s.topic);
    if (w == writers.end()) continue;
    if (ns0 < 0) ns0 = s.time_ns;
    if (rate > 0)
      std::this_thread::sleep_until(t0 + std::chrono::nanoseconds(static_cast<long long>(
                                             static_cast<double>(s.time_ns - ns0) / rate)));
    w->second->write_cdr(s.data);
    ++written;
  }
  return written;
}

}  // namespace narrate::introspect
