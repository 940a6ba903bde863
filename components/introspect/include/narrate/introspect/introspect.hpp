#pragma once
// Looking into a running system from outside, as `ros2 topic` does: which topics the domain has
// (who writes and reads them, in which partitions) and what a run topic carries, sample by
// sample, as JSON. Joins the domain as one more participant; it never writes.

#include <cstddef>
#include <functional>
#include <set>
#include <string>
#include <vector>

namespace narrate::introspect {

/// A topic seen in the domain: its type and the participants on either side.
struct SeenTopic {
  std::string name;       ///< its ROS 2 name ("/robot/state"), else its DDS name
  std::string type;       ///< its ROS 2 type ("sensor_msgs/msg/Image"), else its DDS type
  std::string wire_name;  ///< as DDS names it ("rt/robot/state")
  std::string wire_type;  ///< ("sensor_msgs::msg::dds_::Image_")
  std::set<std::string> partitions;  ///< of its writers and readers ("" is the default one)
  std::set<std::string> writers;     ///< participant names
  std::set<std::string> readers;
};

/// Where to look.
struct Where {
  int domain = 0;
  /// echo: the partition to join; list: only endpoints in it ("" = every partition).
  std::string partition;
};

/// Listens to the domain's discovery for `wait_s` seconds; the topics seen, by name.
std::vector<SeenTopic> discover_topics(const Where& where, double wait_s);

/// Prints (`out`, one JSON object per sample) what run topic `topic` carries in the partition,
/// until `count` samples came (0: no limit), `timeout_s` passed without one (0: no limit), or
/// `stop` says so (asked every 50 ms). Returns the number printed. Throws InputError naming the
/// run topics for a topic that is not one of them.
long echo_topic(const Where& where, const std::string& topic, long count, double timeout_s,
                const std::function<void(const std::string&)>& out,
                const std::function<bool()>& stop);

/// How `narrate bag record` keeps a bag.
enum class BagStorage {
  Mcap,     ///< one MCAP file (profile ros2, zstd chunks): Foxglove and ros2 bag open it
  Sqlite3,  ///< a rosbag2 bag directory (Humble's sqlite3 layout: metadata.yaml, .db3)
};

/// What `narrate bag record` keeps, and for how long.
struct RecordOptions {
  Where where;
  std::vector<std::string> topics;  ///< empty: every run topic
  double duration_s = 0;            ///< 0: until stopped
  long count = 0;                   ///< samples in all; 0: no limit
  BagStorage storage = BagStorage::Mcap;
};

/// Records the run topics' samples, as the serialized bytes that travel, stamped with the time
/// each came, into a new bag at `path` until `stop` says so (asked every 0.1 s), the duration
/// passed or `count` came. What came goes to the bag every 0.1 s and onto disk every 0.5 s: a
/// recorder that is killed loses at most the last 0.5 s (an MCAP bag's open chunk); one that
/// is stopped loses nothing. Returns the samples recorded. Throws InputError for an existing
/// path (a bag is never overwritten), one that cannot be written, or a topic that is not a run
/// topic.
long record_bag(const std::string& path, const RecordOptions& options,
                const std::function<bool()>& stop);

/// One topic of a bag.
struct BagTopic {
  std::string name, type;  ///< type: ROS 2's ("narrate_msgs/msg/Plan")
  long messages = 0;
  long bytes = 0;
  double first_s = 0, last_s = 0;  ///< received, seconds after the recording started
};

/// What a bag holds.
struct BagInfo {
  std::string path;
  std::string format;       ///< "mcap", "rosbag2 sqlite3", "rosbag2 mcap", "narrate-bag-1"
  std::string compression;  ///< "zstd", "" (none)
  long chunks = 0;          ///< MCAP chunks read intact
  std::string started, domain, partition, version;  ///< "" when the bag does not say
  long messages = 0;
  double duration_s = 0;
  std::vector<BagTopic> topics;
  /// Empty: intact. Else what could not be read, with the offset or record where it failed;
  /// the counts are then of what was readable before it.
  std::vector<std::string> problems;
};

/// Reads what any bag holds: an MCAP file, a rosbag2 bag (its directory or a .db3 file) or a
/// narrate-bag-1 file. InputError for a missing path or one that is none of these.
BagInfo bag_info(const std::string& path);

/// Writes a bag's samples again (`topics`: empty for all; of a damaged bag, what is intact), in
/// the order they were received and with their spacing divided by `rate` (0: as fast as
/// possible), after waiting `delay_s` for readers to match. Returns the samples written.
long play_bag(const std::string& path, const Where& where, double rate, double delay_s,
              const std::vector<std::string>& topics, const std::function<bool()>& stop);

/// Where `narrate viz` listens and which run it joins.
struct VizOptions {
  Where where;
  std::string host = "127.0.0.1";  ///< "0.0.0.0": every interface
  int port = 8765;                 ///< 0: any free port
  /// A client with this many bytes unsent is skipped: its samples are dropped and counted.
  std::size_t client_buffer_bytes = 4u << 20;
};

/// What the live view did.
struct VizReport {
  int port = 0;
  long sent = 0, dropped = 0, protocol_errors = 0;
};

/// A Foxglove WebSocket server (foxglove.websocket.v1) for the run: every run topic advertised
/// with its ros2msg schema and read from DDS only while a client is subscribed to it (a latched
/// one then starts with its current value), each sample forwarded as CDR to them, until
/// `stop` says so (asked every 0.1 s). `listening` is told the port once clients may connect. A
/// slow or stalled client never slows the run: what it cannot take is dropped and counted.
/// Throws InputError naming host:port when it cannot listen.
VizReport serve_viz(const VizOptions& options, const std::function<void(int port)>& listening,
                    const std::function<bool()>& stop);

}  // namespace narrate::introspect
