#pragma once
// A run topic's samples handled without naming their type: read as JSON or as the CDR bytes
// that travel (record), written back from those bytes (play). One table of the run's types.

#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <vector>

#include "narrate/dds/bus.hpp"
#include "narrate/nodes/topics.hpp"

namespace narrate::introspect {

/// One sample of some run type, as JSON or as its serialized bytes (CDR with encapsulation).
class AnySample {
 public:
  virtual ~AnySample() = default;
  virtual nlohmann::json json() const = 0;
  virtual std::vector<std::uint8_t> cdr() const = 0;
};

/// Reads `topic` with the QoS of `kind`, handing each sample to `on_sample` in the middleware's
/// thread. The handle keeps the reader; throws std::logic_error for a type not in the table.
std::shared_ptr<void> subscribe_any(dds::Bus& bus, const nodes::TopicSpec& topic,
                                    dds::TopicKind kind,
                                    std::function<void(const AnySample&)> on_sample);

/// The wall clock in ns since the epoch: the stamps of recorded and forwarded samples (rosbag2's
/// and Foxglove's clock).
std::int64_t epoch_ns();

/// How an observer (echo, the live view) reads a topic: latched and event topics as their
/// readers do (a late joiner gets the current value, every event); lockstep data best effort, so
/// an observer never holds a writer back.
dds::TopicKind observer_kind(dds::TopicKind kind);

/// A writer of some run type that takes serialized samples.
class AnyWriter {
 public:
  virtual ~AnyWriter() = default;
  /// Throws InputError for bytes that are not a sample of the topic's type.
  virtual void write_cdr(const std::vector<std::uint8_t>& bytes) = 0;
  virtual int matched() const = 0;
};

/// A writer of `topic` with its own QoS.
std::unique_ptr<AnyWriter> make_writer(dds::Bus& bus, const nodes::TopicSpec& topic);

}  // namespace narrate::introspect
