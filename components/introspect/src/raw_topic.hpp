#pragma once
// A run topic read as the bytes that travel (CDR with its encapsulation) and nothing else: the
// recorder and the live view hand samples on as they came, without the IDL type in between (no
// deserializing into it and serializing again).

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>

#include "narrate/dds/bus.hpp"
#include "narrate/nodes/topics.hpp"

namespace narrate::introspect {

/// Reads `topic` with the QoS of `kind`, handing each sample's bytes to `on_sample` in the
/// middleware's thread (the bytes are valid during the call only). The handle keeps the reader.
std::shared_ptr<void> subscribe_raw(
    dds::Bus& bus, const nodes::TopicSpec& topic, dds::TopicKind kind,
    std::function<void(const std::uint8_t* data, std::size_t size)> on_sample);

}  // namespace narrate::introspect
