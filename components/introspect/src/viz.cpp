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

viz::ChannelSpec channel_of(const nodes::TopicSpec& t) {
  viz::ChannelSpec c;
  c.topic = t.name;
  c.schema_name = t.type;
  c.schema = msgs::ros2msg_schema(t.type);
  return c;
}

}  // namespace

// The run topics as channels, each read from DDS only while some client is subscribed to it: a
// live view nobody watches, or watches a few topics of, costs the run only those.
class LiveTopics {
 public:
  LiveTopics(dds::Bus& bus, viz::Server& server) : bus_(bus), server_(server) {
    for (const nodes::TopicSpec& t : nodes::run_topics())
      topics_.push_back({&t, server.add_channel(channel_of(t)), nullptr});
  }
  /// Opens the readers of the topics that gained a subscriber, closes those that lost all.
  void sync() {
    for (Topic& t : topics_) {
      const bool wanted = server_.subscribed(t.channel);
      if (wanted && !t.reader) t.reader = open(t);
      if (!wanted && t.reader) t.reader.reset();
    }
  }
  /// Closes every reader: nothing is published after this.
  void close() {
    for (Topic& t : topics_) t.reader.reset();
  }

 private:
  struct Topic {
    const nodes::TopicSpec* spec;
    std::uint32_t channel;
    std::shared_ptr<void> reader;
  };
  // In the middleware's thread: serialized again for the clients (the typed reader takes the
  // fixed-size types through data sharing, sparing the writers a serialization); the server
  // copies it and never blocks. A latched topic's reader gets its current value on opening.
  std::shared_ptr<void> open(const Topic& t) {
    viz::Server& server = server_;
    const std::uint32_t channel = t.channel;
    return subscribe_any(
        bus_, *t.spec, observer_kind(t.spec->kind), [&server, channel](const AnySample& s) {
          if (!server.subscribed(channel)) return;
          const std::vector<std::uint8_t> cdr = s.cdr();
          server.publish(channel, static_cast<std::uint64_t>(epoch_ns()), cdr.data(), cdr.size());
        });
  }

  dds::Bus& bus_;
  viz::Server& server_;
  std::vector<Topic> topics_;
};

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
  LiveTopics topics(bus, server);
  if (listening) listening(server.port());
  while (!(stop && stop())) {
    topics.sync();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  topics.close();
  const viz::ServerStats s = server.stats();
  return {server.port(), s.sent, s.dropped, s.protocol_errors};
}

}  // namespace narrate::introspect
