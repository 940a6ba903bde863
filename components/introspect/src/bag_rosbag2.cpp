// rosbag2 bags as ROS 2 Humble's sqlite3 storage writes them, so `ros2 bag info|play` opens ours
// and we open theirs: a directory with metadata.yaml (version 5) and <name>_0.db3 holding
//   schema(schema_version, ros_distro)                           version 3, "humble"
//   topics(id, name, type, serialization_format, offered_qos_profiles)
//   messages(id, topic_id, timestamp, data)                      timestamp: ns since the epoch
// A rosbag2 directory of MCAP files (storage_identifier mcap) is read too.

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>

#include "bag_formats.hpp"
#include "narrate/core/error.hpp"

namespace narrate::introspect::storage {
namespace {

namespace fs = std::filesystem;

constexpr int kSchemaVersion = 3;
constexpr int kMetadataVersion = 5;

void write_metadata(const fs::path& dir, const std::string& file, const std::vector<Topic>& topics,
                    const std::vector<long>& counts, std::int64_t first_ns, std::int64_t last_ns) {
  long total = 0;
  for (long c : counts) total += c;
  YAML::Emitter y;
  y << YAML::BeginMap << YAML::Key << "rosbag2_bagfile_information" << YAML::Value
    << YAML::BeginMap;
  y << YAML::Key << "version" << YAML::Value << kMetadataVersion;
  y << YAML::Key << "storage_identifier" << YAML::Value << "sqlite3";
  const auto span = [&](const char* key, std::int64_t ns, const char* unit) {
    y << YAML::Key << key << YAML::Value << YAML::BeginMap << YAML::Key << unit << YAML::Value << ns
      << YAML::EndMap;
  };
  span("duration", last_ns - first_ns, "nanoseconds");
  span("starting_time", first_ns, "nanoseconds_since_epoch");
  y << YAML::Key << "message_count" << YAML::Value << total;
  y << YAML::Key << "topics_with_message_count" << YAML::Value << YAML::BeginSeq;
  for (std::size_t i = 0; i < topics.size(); ++i) {
    y << YAML::BeginMap << YAML::Key << "topic_metadata" << YAML::Value << YAML::BeginMap;
    y << YAML::Key << "name" << YAML::Value << topics[i].name;
    y << YAML::Key << "type" << YAML::Value << topics[i].type;
    y << YAML::Key << "serialization_format" << YAML::Value << "cdr";
    y << YAML::Key << "offered_qos_profiles" << YAML::Value << topics[i].qos;
    y << YAML::EndMap << YAML::Key << "message_count" << YAML::Value << counts[i] << YAML::EndMap;
  }
  y << YAML::EndSeq;
  y << YAML::Key << "compression_format" << YAML::Value << "";
  y << YAML::Key << "compression_mode" << YAML::Value << "";
  y << YAML::Key << "relative_file_paths" << YAML::Value << YAML::BeginSeq << file << YAML::EndSeq;
  y << YAML::Key << "files" << YAML::Value << YAML::BeginSeq << YAML::BeginMap;
  y << YAML::Key << "path" << YAML::Value << file;
  span("starting_time", first_ns, "nanoseconds_since_epoch");
  span("duration", last_ns - first_ns, "nanoseconds");
  y << YAML::Key << "message_count" << YAML::Value << total << YAML::EndMap << YAML::EndSeq;
  y << YAML::EndMap << YAML::EndMap;
  const fs::path tmp = dir / "metadata.yaml.tmp";
  {
    std::ofstream out(tmp);
    out << y.c_str() << "\n";
    if (!out) throw InputError("bag " + dir.string() + ": cannot write metadata.yaml");
  }
  fs::rename(tmp, dir / "metadata.yaml");  // whole or not at all
}

fs::path new_directory(const std::string& path) {
  const fs::path dir(path);
  std::error_code ec;
  if (fs::exists(dir, ec))
    throw InputError("bag " + path + ": it exists (a recording never overwrites one)");
  if (!fs::create_directory(dir, ec))
    throw InputError("bag " + path + ": cannot create the directory (" + ec.message() + ")");
  return dir;
}

std::string file_name_of(const fs::path& dir) {
  const std::string base = fs::absolute(dir).lexically_normal().filename().string();
  return (base.empty() ? std::string("bag") : base) + "_0.db3";
}

class Rosbag2Sink final : public Sink {
 public:
  Rosbag2Sink(const std::string& path, const std::vector<Topic>& topics, const Meta&)
      : dir_(new_directory(path)),
        file_(file_name_of(dir_)),
        db_((dir_ / file_).string(), SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE),
        topics_(topics),
        counts_(topics.size(), 0) {
    db_.exec(
        "CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);"
        "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,"
        " serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL);"
        "CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL,"
        " timestamp INTEGER NOT NULL, data BLOB NOT NULL);"
        "CREATE INDEX timestamp_idx ON messages (timestamp ASC);");
    db_.exec("INSERT INTO schema VALUES(" + std::to_string(kSchemaVersion) + ", 'humble')");
    Statement t(db_, "INSERT INTO topics VALUES(?, ?, ?, 'cdr', ?)");
    for (std::size_t i = 0; i < topics.size(); ++i) {
      t.bind(1, static_cast<std::int64_t>(i + 1));
      t.bind(2, topics[i].name);
      t.bind(3, topics[i].type);
      t.bind(4, topics[i].qos);
      t.step();
      t.reset();
    }
    // A recording killed before close() still is a bag (its counts read 0; ros2 bag reindex
    // or narrate bag info counts the messages).
    write_metadata(dir_, file_, topics_, counts_, 0, 0);
  }

  void write(std::vector<Sample> samples) override {
    if (samples.empty()) return;
    Statement insert(db_, "INSERT INTO messages(topic_id, timestamp, data) VALUES(?, ?, ?)");
    db_.exec("BEGIN");
    for (const Sample& s : samples) {
      insert.bind(1, static_cast<std::int64_t>(s.topic + 1));
      insert.bind(2, s.time_ns);
      sqlite3_bind_blob(insert.get(), 3, s.data.data(), static_cast<int>(s.data.size()),
                        SQLITE_STATIC);
      insert.step();
      insert.reset();
      ++counts_.at(s.topic);
      if (first_ns_ < 0) first_ns_ = s.time_ns;
      last_ns_ = s.time_ns;
    }
    db_.exec("COMMIT");
  }
  void flush() override {}  // every write() is a committed transaction
  void close() override {
    write_metadata(dir_, file_, topics_, counts_, std::max<std::int64_t>(first_ns_, 0),
                   std::max(last_ns_, first_ns_));
  }

 private:
  fs::path dir_;
  std::string file_;
  Db db_;
  std::vector<Topic> topics_;
  std::vector<long> counts_;
  std::int64_t first_ns_ = -1, last_ns_ = 0;
};

// One .db3 file's topics and messages, appended to `out` (topics by name, so that the files of
// one bag share them).
void read_db3(const fs::path& file, Contents& out) {
  Db db(file.string(), SQLITE_OPEN_READONLY);
  std::map<std::int64_t, std::size_t> topic_of;
  {
    const bool has_qos = [&] {
      Statement q(db,
                  "SELECT COUNT(*) FROM pragma_table_info('topics')"
                  " WHERE name = 'offered_qos_profiles'");
      return q.step() && sqlite3_column_int(q.get(), 0) > 0;
    }();
    Statement t(db, std::string("SELECT id, name, type") +
                        (has_qos ? ", offered_qos_profiles" : ", ''") + " FROM topics");
    while (t.step()) {
      std::size_t index = out.topics.size();
      for (std::size_t i = 0; i < out.topics.size(); ++i)
        if (out.topics[i].name == t.text(1)) index = i;
      if (index == out.topics.size()) out.topics.push_back({t.text(1), t.text(2), t.text(3)});
      topic_of[sqlite3_column_int64(t.get(), 0)] = index;
    }
  }
  read_sample_rows(db, "SELECT id, topic_id, timestamp, data FROM messages ORDER BY id", topic_of,
                   out);
}

// The files a rosbag2 directory lists (or, without metadata.yaml, the .db3 files it holds).
std::vector<fs::path> files_of(const fs::path& dir, std::string& storage, Contents& out) {
  std::vector<fs::path> files;
  const fs::path meta = dir / "metadata.yaml";
  if (!fs::exists(meta)) {
    out.problems.push_back(dir.string() + ": no metadata.yaml; reading its .db3 files");
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().extension() == ".db3") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    storage = "sqlite3";
    return files;
  }
  try {
    const YAML::Node info = YAML::LoadFile(meta.string())["rosbag2_bagfile_information"];
    storage = info["storage_identifier"].as<std::string>("sqlite3");
    for (const auto& f : info["relative_file_paths"]) files.push_back(dir / f.as<std::string>());
  } catch (const YAML::Exception& e) {
    throw InputError("bag " + meta.string() + ": " + e.what());
  }
  return files;
}

}  // namespace

std::unique_ptr<Sink> rosbag2_sink(const std::string& path, const std::vector<Topic>& topics,
                                   const Meta& meta) {
  return std::make_unique<Rosbag2Sink>(path, topics, meta);
}

Contents read_rosbag2(const std::string& path) {
  Contents out;
  const fs::path p(path);
  if (!fs::is_directory(p)) {  // one .db3 file
    out.format = "rosbag2 sqlite3";
    read_db3(p, out);
  } else {
    std::string storage;
    const auto files = files_of(p, storage, out);
    out.format = "rosbag2 " + storage;
    for (const fs::path& f : files) {
      if (!fs::exists(f)) {
        out.problems.push_back(f.string() + ": listed in metadata.yaml, missing");
        continue;
      }
      if (storage == "mcap") {
        Contents c = read_mcap(f.string());
        std::vector<std::size_t> index_of;
        for (const Topic& t : c.topics) {
          std::size_t index = out.topics.size();
          for (std::size_t i = 0; i < out.topics.size(); ++i)
            if (out.topics[i].name == t.name) index = i;
          if (index == out.topics.size()) out.topics.push_back(t);
          index_of.push_back(index);
        }
        for (Sample& s : c.samples)
          out.samples.push_back({index_of[s.topic], s.time_ns, std::move(s.data)});
        out.problems.insert(out.problems.end(), c.problems.begin(), c.problems.end());
        out.compression = c.compression;
        out.chunks += c.chunks;
      } else if (storage == "sqlite3") {
        read_db3(f, out);
      } else {
        throw InputError("bag " + path + ": storage \"" + storage +
                         "\" is neither sqlite3 nor mcap");
      }
    }
  }
  if (!out.samples.empty()) out.meta.start_ns = out.samples.front().time_ns;
  return out;
}

}  // namespace narrate::introspect::storage
