#pragma once
// narrate viz: a Foxglove WebSocket server (subprotocol foxglove.websocket.v1, the server side of
// https://github.com/foxglove/ws-protocol) that the Foxglove app connects to for a live view.
// The server advertises channels, takes subscribe/unsubscribe from its clients and sends each
// published sample to the clients subscribed to its channel. It offers no capabilities (no client
// publishing, parameters, services, time or assets).

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

namespace narrate::viz {

/// A topic the server advertises: its name and its ROS 2 type (ros2msg text with dependencies, as
/// rosbag2 writes it).
struct ChannelSpec {
  std::string topic;
  std::string encoding = "cdr";
  std::string schema_name;  // "sensor_msgs/msg/JointState"
  std::string schema;
  std::string schema_encoding = "ros2msg";
};

struct ServerOptions {
  std::string host = "127.0.0.1";
  int port = 8765;  // 0: any free port
  std::string name = "narrate";
  /// A client with this many unsent message bytes or more is skipped: its samples are dropped and
  /// counted. What one client holds unsent stays below this plus one message. A message counts
  /// its bytes on the wire and about 250 bytes of bookkeeping.
  std::size_t client_buffer_bytes = 4u << 20;
};

/// What the server did so far.
struct ServerStats {
  int clients = 0;           // connected now
  long subscriptions = 0;    // held by the connected clients now
  long sent = 0;             // message frames handed to a client's connection
  long dropped = 0;          // message frames not sent: the client's unsent bytes were at the limit
                             // (or it was closing)
  long protocol_errors = 0;  // client messages refused with a status: errors (the client is then
                             // closed) and warnings (unknown channel or subscription ids, ignored)
  long peak_unsent_bytes = 0;  // the most unsent message bytes one client had at once
};

/// A Foxglove WebSocket server on its own thread.
///
/// Bad input from a client (text that is not JSON, an unknown op, a malformed subscribe or
/// unsubscribe, any binary message: the server offers no capability that takes one) gets a status
/// of level 2 (error) naming what was wrong, and that client is then closed (close code 1008,
/// policy violation); other clients are unaffected. A well-formed request naming ids that do not
/// exist (a subscribe to a channel not advertised, a subscription id in use, an unsubscribe of an
/// unknown subscription) gets a status of level 1 (warning) naming the id and is ignored, as the
/// protocol permits; so are ops of the protocol that need a capability the server does not offer.
class Server {
 public:
  /// Binds and listens before returning; throws narrate::InputError naming host:port if it cannot
  /// (the port is taken, the host is not an address of this machine).
  explicit Server(ServerOptions options);
  /// Closes every connection (code 1001, going away; a client that does not answer the close is
  /// dropped after about a second) and joins the server's thread. No other member may be running
  /// or called while or after it runs.
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  /// The bound port.
  int port() const;

  /// Advertised now to the connected clients and to every later one. Throws narrate::InputError
  /// if the topic is empty. Channel ids are never reused.
  std::uint32_t add_channel(const ChannelSpec& c);
  /// Unadvertise: its subscriptions end; an unknown id is ignored.
  void remove_channel(std::uint32_t id);

  /// Never blocks on a client and may be called from any thread (DDS listener threads): the
  /// payload goes to every client subscribed to the channel whose unsent bytes are below
  /// client_buffer_bytes; others drop it (counted). The bytes are copied; sending happens on the
  /// server's thread. An unknown channel or one without subscribers costs a lookup.
  void publish(std::uint32_t channel, std::uint64_t log_time_ns, const std::uint8_t* data,
               std::size_t size);

  /// True when some client is subscribed to `channel` (lets the caller skip work).
  bool subscribed(std::uint32_t channel) const;

  ServerStats stats() const;

  /// Waits until `done()` holds, asking it again whenever a client connects or leaves or a
  /// subscription changes (a handshake for callers that need a client's state); false after
  /// `timeout_s` without.
  bool wait_until(const std::function<bool()>& done, double timeout_s) const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace narrate::viz
