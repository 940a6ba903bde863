// The SQLite handles of the sqlite3 bag formats, and the first narrate bags (narrate-bag-1, read
// only):
//   meta(key, value)                              format, started, domain, partition, version
//   topics(id, name, type)                        type as Fast DDS named it ("narrate::msg::Plan")
//   messages(id, topic_id, received_ns, data)    received_ns: since the recording started

#include <filesystem>
#include <map>

#include "bag_formats.hpp"
#include "narrate/core/error.hpp"

namespace narrate::introspect::storage {

Db::Db(const std::string& path, int flags) : path_(path) {
  if (sqlite3_open_v2(path.c_str(), &db_, flags, nullptr) != SQLITE_OK) {
    const std::string why = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw InputError("bag " + path + ": cannot open (" + why + ")");
  }
}

Db::~Db() { sqlite3_close(db_); }

void Db::exec(const std::string& sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string why = err ? err : "unknown error";
    sqlite3_free(err);
    throw InputError("bag " + path_ + ": " + why);
  }
}

Statement::Statement(Db& db, const std::string& sql) : db_(db) {
  if (sqlite3_prepare_v2(db.get(), sql.c_str(), -1, &s_, nullptr) != SQLITE_OK)
    throw InputError("bag " + db.path() + ": " + sqlite3_errmsg(db.get()));
}

Statement::~Statement() { sqlite3_finalize(s_); }

bool Statement::step() {
  const int rc = sqlite3_step(s_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  throw InputError("bag " + db_.path() + ": " + sqlite3_errmsg(db_.get()));
}

void Statement::reset() {
  sqlite3_reset(s_);
  sqlite3_clear_bindings(s_);
}

std::string Statement::text(int col) {
  const auto* t = sqlite3_column_text(s_, col);
  return t ? reinterpret_cast<const char*>(t) : "";
}

void Statement::bind(int col, const std::string& text) {
  sqlite3_bind_text(s_, col, text.c_str(), -1, SQLITE_TRANSIENT);
}

void Statement::bind(int col, std::int64_t value) { sqlite3_bind_int64(s_, col, value); }

bool sqlite_has_table(const std::string& path, const std::string& table) {
  try {
    Db db(path, SQLITE_OPEN_READONLY);
    Statement q(db, "SELECT name FROM sqlite_master WHERE type = 'table' AND name = ?");
    q.bind(1, table);
    return q.step();
  } catch (const InputError&) {  // not an SQLite file at all
    return false;
  }
}

void read_sample_rows(Db& db, const std::string& query,
                      const std::map<std::int64_t, std::size_t>& topic_of, Contents& out) {
  Statement m(db, query);
  std::int64_t row = 0;
  try {
    while (m.step()) {
      row = sqlite3_column_int64(m.get(), 0);
      const auto topic = topic_of.find(sqlite3_column_int64(m.get(), 1));
      if (topic == topic_of.end()) {
        out.problems.push_back("bag " + db.path() + ": message row " + std::to_string(row) +
                               ": topic id " + std::to_string(sqlite3_column_int64(m.get(), 1)) +
                               " is not in the topics table");
        return;
      }
      const auto* p = static_cast<const std::uint8_t*>(sqlite3_column_blob(m.get(), 3));
      const int n = sqlite3_column_bytes(m.get(), 3);
      out.samples.push_back({topic->second, sqlite3_column_int64(m.get(), 2), {p, p + n}});
    }
  } catch (const InputError& e) {
    out.problems.push_back(std::string(e.what()) + " (after message row " + std::to_string(row) +
                           "; " + std::to_string(out.samples.size()) +
                           " samples before it are intact)");
  }
}

namespace {

// "narrate::msg::Plan" (as the first bags name types) -> "narrate_msgs/msg/Plan".
std::string ros_type_of_legacy(const std::string& t) {
  std::string pkg = t.substr(0, t.find("::"));
  if (pkg == "narrate") pkg = "narrate_msgs";
  return pkg + "/msg/" + t.substr(t.rfind("::") + 2);
}

}  // namespace

Contents read_legacy(const std::string& path) {
  Db db(path, SQLITE_OPEN_READONLY);
  Contents out;
  out.format = "narrate-bag-1";
  std::map<std::string, std::string> meta;
  {
    Statement q(db, "SELECT key, value FROM meta");
    while (q.step()) meta[q.text(0)] = q.text(1);
  }
  out.meta = {meta["started"], meta["domain"], meta["partition"], meta["version"], 0};
  std::map<std::int64_t, std::size_t> topic_of;  // the file's topic id -> index
  {
    Statement t(db, "SELECT id, name, type FROM topics ORDER BY id");
    while (t.step()) {
      topic_of[sqlite3_column_int64(t.get(), 0)] = out.topics.size();
      out.topics.push_back({t.text(1), ros_type_of_legacy(t.text(2)), ""});
    }
  }
  read_sample_rows(db, "SELECT id, topic_id, received_ns, data FROM messages ORDER BY id", topic_of,
                   out);
  return out;
}

}  // namespace narrate::introspect::storage
