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
  std::string name;
  std::string type;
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

}  // namespace narrate::introspect
