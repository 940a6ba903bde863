// narrate viz: the run's topics served live to Foxglove (components/viz), each sample's CDR bytes
// as they travelled, with its ros2msg schema.

#include <chrono>
#include <thread>

#include "any_topic.hpp"
#include "narrate/introspect/introspect.hpp"
#include "narrate/msgs/definitions.hpp"
#include "narrate/viz/server.hpp"

namespace narrate::introspect {
namespace {

std::uint64_t epoch_ns() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

viz::ChannelSpec channel_of(const nodes::TopicSpec& t) {
  viz::ChannelSpec c;
  c.topic = t.name;
  c.schema_name = t.type;
  c.schema = msgs::ros2msg_schema(t.type);
  return c;
}

}  // namespace

VizReport serve_viz(const VizOptions& options, const std::function<void(int)>& listening,
                    const std::function<bool()>& stop) {
  viz::ServerOptions so;
  so.host = options.host;
  so.port = options.port;
  so.client_buffer_bytes = options.client_buffer_bytes;
  so.name = "narrate (partition " + options.where.partition + ")";
  viz::Server server(so);
  dds::BusOptions b;
  b.domain = options.where.domain;
  b.partition = options.where.partition;
  b.name = "narrate_viz";
  dds::Bus bus(b);
  std::vector<std::shared_ptr<void>> readers;
  for (const nodes::TopicSpec& t : nodes::run_topics()) {
    const std::uint32_t channel = server.add_channel(channel_of(t));
    // In the middleware's thread: serialized again only when a client wants it (the typed
    // reader takes the fixed-size types through data sharing, sparing the writers a
    // serialization); the server copies it and never blocks.
    readers.push_back(
        subscribe_any(bus, t, observer_kind(t.kind), [&server, channel](const AnySample& s) {
          if (!server.subscribed(channel)) return;
          const std::vector<std::uint8_t> cdr = s.cdr();
          server.publish(channel, epoch_ns(), cdr.data(), cdr.size());
        }));
  }
  if (listening) listening(server.port());
  while (!(stop && stop())) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  readers.clear();  // nothing is published after this
  const viz::ServerStats s = server.stats();
  return {server.port(), s.sent, s.dropped, s.protocol_errors};
}

}  // namespace narrate::introspect
