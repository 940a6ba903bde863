// Bags: SQLite files of the run topics' samples as the CDR bytes that travelled.
//   meta(key, value)                              started, domain, partition, version
//   topics(id, name, type)
//   messages(id, topic_id, received_ns, data)    received_ns: since the recording started

#include <sqlite3.h>

#include <chrono>
#include <ctime>
#include <deque>
#include <filesystem>
#include <map>
#include <mutex>
#include <thread>

#include "any_topic.hpp"
#include "narrate/core/error.hpp"
#include "narrate/introspect/introspect.hpp"

namespace narrate::introspect {
namespace {

// One open SQLite database; errors name the file.
class Db {
 public:
  Db(const std::string& path, int flags) : path_(path) {
    if (sqlite3_open_v2(path.c_str(), &db_, flags, nullptr) != SQLITE_OK) {
      const std::string why = db_ ? sqlite3_errmsg(db_) : "out of memory";
      sqlite3_close(db_);
      db_ = nullptr;
      throw InputError("bag " + path + ": cannot open (" + why + ")");
    }
  }
  ~Db() { sqlite3_close(db_); }
  Db(const Db&) = delete;
  Db& operator=(const Db&) = delete;
  void exec(const std::string& sql) {
    char* err = nullptr;
    if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
      const std::string why = err ? err : "unknown error";
      sqlite3_free(err);
      throw InputError("bag " + path_ + ": " + why);
    }
  }
  sqlite3* get() { return db_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  sqlite3* db_ = nullptr;
};

// One prepared statement.
class Statement {
 public:
  Statement(Db& db, const std::string& sql) : db_(db) {
    if (sqlite3_prepare_v2(db.get(), sql.c_str(), -1, &s_, nullptr) != SQLITE_OK)
      throw InputError("bag " + db.path() + ": " + sqlite3_errmsg(db.get()));
  }
  ~Statement() { sqlite3_finalize(s_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  sqlite3_stmt* get() { return s_; }
  bool step() {
    const int rc = sqlite3_step(s_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw InputError("bag " + db_.path() + ": " + sqlite3_errmsg(db_.get()));
  }
  void reset() {
    sqlite3_reset(s_);
    sqlite3_clear_bindings(s_);
  }
  std::string text(int col) {
    const auto* t = sqlite3_column_text(s_, col);
    return t ? reinterpret_cast<const char*>(t) : "";
  }

 private:
  Db& db_;
  sqlite3_stmt* s_ = nullptr;
};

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

const std::string& existing(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) throw InputError("bag " + path + ": no such file");
  return path;
}

// An existing bag, open read-only, and its meta table; InputError naming the file when it is
// missing or not a bag.
struct ExistingBag {
  explicit ExistingBag(const std::string& path) : db(existing(path), SQLITE_OPEN_READONLY) {
    try {
      Statement q(db, "SELECT key, value FROM meta");
      while (q.step()) meta[q.text(0)] = q.text(1);
    } catch (const InputError&) {  // no meta table: another SQLite file, or none at all
    }
    if (meta["format"] != "narrate-bag-1")
      throw InputError("bag " + path + ": not a bag (no narrate-bag-1 meta table)");
  }
  Db db;
  std::map<std::string, std::string> meta;
};

// A sample on its way from the middleware's thread to the file.
struct Received {
  int topic_id;
  long long ns;
  std::vector<std::uint8_t> data;
};

}  // namespace

long record_bag(const std::string& path, const RecordOptions& options,
                const std::function<bool()>& stop) {
  const auto topics = chosen(options.topics);
  if (std::filesystem::exists(path))
    throw InputError("bag " + path + ": the file exists (a recording never overwrites one)");
  Db db(path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  db.exec(
      "CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT);"
      "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT UNIQUE, type TEXT);"
      "CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER, received_ns INTEGER,"
      " data BLOB);");
  {
    Statement meta(db, "INSERT INTO meta VALUES(?, ?)");
    const std::map<std::string, std::string> m = {{"format", "narrate-bag-1"},
                                                  {"started", now_utc()},
                                                  {"domain", std::to_string(options.where.domain)},
                                                  {"partition", options.where.partition},
                                                  {"version", NARRATE_VERSION}};
    for (const auto& [k, v] : m) {
      sqlite3_bind_text(meta.get(), 1, k.c_str(), -1, SQLITE_TRANSIENT);
      sqlite3_bind_text(meta.get(), 2, v.c_str(), -1, SQLITE_TRANSIENT);
      meta.step();
      meta.reset();
    }
    Statement topic(db, "INSERT INTO topics VALUES(?, ?, ?)");
    for (std::size_t i = 0; i < topics.size(); ++i) {
      sqlite3_bind_int(topic.get(), 1, static_cast<int>(i + 1));
      sqlite3_bind_text(topic.get(), 2, topics[i]->name.c_str(), -1, SQLITE_TRANSIENT);
      sqlite3_bind_text(topic.get(), 3, topics[i]->type.c_str(), -1, SQLITE_TRANSIENT);
      topic.step();
      topic.reset();
    }
  }
  std::mutex mutex;
  std::deque<Received> queue;
  long taken = 0;  // samples accepted (up to options.count)
  const auto t0 = std::chrono::steady_clock::now();
  dds::BusOptions b;
  b.domain = options.where.domain;
  b.partition = options.where.partition;
  b.name = "narrate_bag_record";
  dds::Bus bus(b);
  std::vector<std::shared_ptr<void>> readers;
  for (std::size_t i = 0; i < topics.size(); ++i) {
    const int id = static_cast<int>(i + 1);
    // Every topic as its own readers read it: lockstep ones reliably (nothing lost; with
    // keep-last history a slow recorder never holds a writer back).
    readers.push_back(subscribe_any(bus, *topics[i], topics[i]->kind, [&, id](const AnySample& s) {
      const long long ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                               std::chrono::steady_clock::now() - t0)
                               .count();
      std::vector<std::uint8_t> data = s.cdr();
      std::lock_guard<std::mutex> lock(mutex);
      if (options.count > 0 && taken >= options.count) return;
      ++taken;
      queue.push_back({id, ns, std::move(data)});
    }));
  }
  Statement insert(db, "INSERT INTO messages(topic_id, received_ns, data) VALUES(?, ?, ?)");
  long written = 0;
  const auto flush = [&] {
    std::deque<Received> batch;
    {
      std::lock_guard<std::mutex> lock(mutex);
      batch.swap(queue);
    }
    if (batch.empty()) return;
    db.exec("BEGIN");
    for (const Received& r : batch) {
      sqlite3_bind_int(insert.get(), 1, r.topic_id);
      sqlite3_bind_int64(insert.get(), 2, r.ns);
      sqlite3_bind_blob(insert.get(), 3, r.data.data(), static_cast<int>(r.data.size()),
                        SQLITE_STATIC);
      insert.step();
      insert.reset();
    }
    db.exec("COMMIT");
    written += static_cast<long>(batch.size());
  };
  for (;;) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    flush();
    bool full;
    {
      std::lock_guard<std::mutex> lock(mutex);
      full = options.count > 0 && taken >= options.count;
    }
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (full || (options.duration_s > 0 && elapsed >= options.duration_s) || (stop && stop()))
      break;
  }
  readers.clear();  // no sample comes after this
  flush();
  return written;
}

BagInfo bag_info(const std::string& path) {
  ExistingBag bag(path);
  Db& db = bag.db;
  auto& m = bag.meta;
  BagInfo info;
  info.path = path;
  info.started = m["started"];
  info.domain = m["domain"];
  info.partition = m["partition"];
  info.version = m["version"];
  Statement q(db,
              "SELECT t.name, t.type, COUNT(m.id), COALESCE(SUM(LENGTH(m.data)), 0),"
              " MIN(m.received_ns), MAX(m.received_ns) FROM topics t"
              " LEFT JOIN messages m ON m.topic_id = t.id GROUP BY t.id ORDER BY t.id");
  long long first = -1, last = 0;
  while (q.step()) {
    BagTopic t;
    t.name = q.text(0);
    t.type = q.text(1);
    t.messages = sqlite3_column_int64(q.get(), 2);
    t.bytes = sqlite3_column_int64(q.get(), 3);
    if (t.messages > 0) {
      const long long a = sqlite3_column_int64(q.get(), 4), z = sqlite3_column_int64(q.get(), 5);
      t.first_s = a * 1e-9;
      t.last_s = z * 1e-9;
      first = first < 0 ? a : std::min(first, a);
      last = std::max(last, z);
    }
    info.messages += t.messages;
    info.topics.push_back(t);
  }
  info.duration_s = first < 0 ? 0.0 : (last - first) * 1e-9;
  return info;
}

long play_bag(const std::string& path, const Where& where, double rate, double delay_s,
              const std::vector<std::string>& topics, const std::function<bool()>& stop) {
  const auto wanted = chosen(topics);
  ExistingBag bag(path);
  Db& db = bag.db;
  dds::BusOptions b;
  b.domain = where.domain;
  b.partition = where.partition;
  b.name = "narrate_bag_play";
  dds::Bus bus(b);
  std::map<int, std::unique_ptr<AnyWriter>> writers;  // by the bag's topic id
  {
    Statement t(db, "SELECT id, name, type FROM topics");
    while (t.step()) {
      const std::string name = t.text(1);
      for (const nodes::TopicSpec* w : wanted)
        if (w->name == name) {
          if (w->type != t.text(2))
            throw InputError("bag " + path + ": " + name + " holds " + t.text(2) +
                             ", the run's topic is " + w->type);
          writers[sqlite3_column_int(t.get(), 0)] = make_writer(bus, *w);
        }
    }
  }
  std::this_thread::sleep_for(std::chrono::duration<double>(delay_s));
  Statement m(db, "SELECT topic_id, received_ns, data FROM messages ORDER BY id");
  const auto t0 = std::chrono::steady_clock::now();
  long long ns0 = -1;
  long written = 0;
  while (m.step()) {
    if (stop && stop()) break;
    const auto w = writers.find(sqlite3_column_int(m.get(), 0));
    if (w == writers.end()) continue;
    const long long ns = sqlite3_column_int64(m.get(), 1);
    if (ns0 < 0) ns0 = ns;
    if (rate > 0)
      std::this_thread::sleep_until(t0 + std::chrono::nanoseconds(static_cast<long long>(
                                             static_cast<double>(ns - ns0) / rate)));
    const auto* p = static_cast<const std::uint8_t*>(sqlite3_column_blob(m.get(), 2));
    const int n = sqlite3_column_bytes(m.get(), 2);
    w->second->write_cdr(std::vector<std::uint8_t>(p, p + n));
    ++written;
  }
  return written;
}

}  // namespace narrate::introspect
