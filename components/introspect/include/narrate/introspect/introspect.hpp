#pragma once
// Looking into a running system from outside, as `ros2 topic` does: which topics the domain has
// (who writes and reads them, in which partitions) and what a run topic carries, sample by
// sample, as JSON. Joins the domain as one more participant; it never writes.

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

/// What `narrate bag record` keeps, and for how long.
struct RecordOptions {
  Where where;
  std::vector<std::string> topics;  ///< empty: every run topic
  double duration_s = 0;            ///< 0: until stopped
  long count = 0;                   ///< samples in all; 0: no limit
};

/// Records the run topics' samples, as the serialized bytes that travel, into a new SQLite file
/// at `path` until `stop` says so (asked every 0.1 s), the duration passed or `count` came;
/// what came is written every 0.1 s and at the end (a stop loses nothing already received).
/// Returns the samples recorded. Throws InputError for an existing file, a path that cannot be
/// written, or a topic that is not a run topic.
long record_bag(const std::string& path, const RecordOptions& options,
                const std::function<bool()>& stop);

/// One topic of a bag.
struct BagTopic {
  std::string name, type;
  long messages = 0;
  long bytes = 0;
  double first_s = 0, last_s = 0;  ///< received, seconds after the recording started
};

/// What a bag holds.
struct BagInfo {
  std::string path, started, domain, partition, version;
  long messages = 0;
  double duration_s = 0;
  std::vector<BagTopic> topics;
};

/// Reads a bag's summary; InputError for a missing file or one that is not a bag.
BagInfo bag_info(const std::string& path);

/// Writes a bag's samples again (`topics`: empty for all), in the order they were received
/// and with their spacing divided by `rate` (0: as fast as possible), after waiting
/// `delay_s` for readers to match. Returns the samples written.
long play_bag(const std::string& path, const Where& where, double rate, double delay_s,
              const std::vector<std::string>& topics, const std::function<bool()>& stop);

}  // namespace narrate::introspect
