#pragma once
// How bags are kept on disk, apart from DDS: MCAP files (the default), rosbag2 bags (a directory
// with metadata.yaml and .db3 files, Humble's sqlite3 layout) and the first narrate bags (one
// SQLite file, "narrate-bag-1"; read only). The recorder writes samples to a Sink; info and play
// read a bag whole into Contents.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "narrate/dds/topic_kind.hpp"

namespace narrate::introspect::storage {

/// A topic as a bag keeps it.
struct Topic {
  std::string name;  ///< "/robot/state"
  std::string type;  ///< ROS 2 type, "narrate_msgs/msg/RobotStates"
  std::string qos;   ///< rosbag2's offered_qos_profiles YAML ("" when the bag has none)
};

/// One recorded sample: its topic (index into the bag's topics), when it was received and its
/// serialized bytes (CDR with the encapsulation header).
struct Sample {
  std::size_t topic = 0;
  std::int64_t time_ns = 0;  ///< ns since the epoch (narrate-bag-1: since the recording started)
  std::vector<std::uint8_t> data;
};

/// Where and when a recording was made.
struct Meta {
  std::string started;  ///< UTC, ISO 8601
  std::string domain, partition, version;
  std::int64_t start_ns = 0;  ///< when it started, on the samples' clock
};

/// Where a recorder puts its samples. Not thread-safe.
class Sink {
 public:
  virtual ~Sink() = default;
  /// Samples in the order they came.
  virtual void write(std::vector<Sample> samples) = 0;
  /// Puts what was written on disk: a recorder killed after this loses none of it.
  virtual void flush() = 0;
  /// Finishes the bag (summary, metadata).
  virtual void close() = 0;
};

/// A new MCAP file at `path` (profile ros2, ros2msg schemas, zstd chunks). InputError naming
/// the path if it exists or cannot be created.
std::unique_ptr<Sink> mcap_sink(const std::string& path, const std::vector<Topic>& topics,
                                const Meta& meta);
/// A new rosbag2 bag directory at `path`: path/metadata.yaml and path/<name>_0.db3. InputError if
/// it exists or cannot be created.
std::unique_ptr<Sink> rosbag2_sink(const std::string& path, const std::vector<Topic>& topics,
                                   const Meta& meta);

/// What a bag holds.
struct Contents {
  std::string format;       ///< "mcap", "rosbag2 sqlite3", "rosbag2 mcap", "narrate-bag-1"
  std::string compression;  ///< "zstd", "" (none)
  Meta meta;
  std::vector<Topic> topics;
  std::vector<Sample> samples;  ///< in the order they were recorded
  long chunks = 0;              ///< MCAP chunks read intact
  /// Empty: the bag is intact. Else what could not be read, with the offset or record where it
  /// failed; `samples` then holds what was readable before it.
  std::vector<std::string> problems;
};

/// Reads any bag: an MCAP file, a rosbag2 directory (or one of its .db3 files) or a narrate-bag-1
/// file. InputError naming the path for one that is none of these or does not exist.
Contents read_bag(const std::string& path);

/// rosbag2's offered_qos_profiles YAML for a topic of `kind` (a list of one profile, Humble's
/// enum values).
std::string offered_qos_yaml(dds::TopicKind kind);

}  // namespace narrate::introspect::storage
