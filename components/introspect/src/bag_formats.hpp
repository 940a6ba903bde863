#pragma once
// The readers of each bag format (bag_storage.hpp's read_bag picks one) and the SQLite handles
// the sqlite3 formats share.

#include <sqlite3.h>

#include <cstdint>
#include <map>
#include <string>

#include "bag_storage.hpp"

namespace narrate::introspect::storage {

/// An MCAP file.
Contents read_mcap(const std::string& path);
/// A rosbag2 bag: its directory (metadata.yaml and its files) or one .db3 file of it.
Contents read_rosbag2(const std::string& path);
/// A narrate-bag-1 file.
Contents read_legacy(const std::string& path);
/// Whether the SQLite file at `path` has a table called `table`.
bool sqlite_has_table(const std::string& path, const std::string& table);

class Db;

/// Appends the rows of `query` (id, topic id, stamp, data) to `out.samples`, topic ids mapped by
/// `topic_of`; the first row that cannot be read (or names a topic not in the map) ends it, with
/// a problem naming the row and what is intact.
void read_sample_rows(Db& db, const std::string& query,
                      const std::map<std::int64_t, std::size_t>& topic_of, Contents& out);

/// One open SQLite database; errors name the file.
class Db {
 public:
  Db(const std::string& path, int flags);
  ~Db();
  Db(const Db&) = delete;
  Db& operator=(const Db&) = delete;
  void exec(const std::string& sql);
  sqlite3* get() { return db_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  sqlite3* db_ = nullptr;
};

/// One prepared statement.
class Statement {
 public:
  Statement(Db& db, const std::string& sql);
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  sqlite3_stmt* get() { return s_; }
  /// True for a row; false when done. InputError naming the file for an error.
  bool step();
  void reset();
  std::string text(int col);
  void bind(int col, const std::string& text);
  void bind(int col, std::int64_t value);

 private:
  Db& db_;
  sqlite3_stmt* s_ = nullptr;
};

}  // namespace narrate::introspect::storage
