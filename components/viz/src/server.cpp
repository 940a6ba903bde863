// The server over websocketpp 0.8 and standalone asio. Every websocketpp call runs on the server's
// thread, except building a message object in publish(), which touches no connection.
//
// Locks: `mutex_` guards the channels and, for each, the clients subscribed to it (what publish()
// reads). The network thread takes it only to change subscriptions and to copy channel lists,
// never while it calls into websocketpp, so publish() never waits on a socket.
//
// Bounded queues: every message frame handed to a client is counted in that client's `unsent`
// (its bytes on the wire and a fixed amount for its bookkeeping) from the moment publish()
// accepts it until websocketpp frees it, which is when its write to the socket has completed (or
// its connection is gone). publish() accepts a frame only while `unsent` is below
// client_buffer_bytes. Sending is the network thread's: publish() appends the accepted frames to
// an outbox and posts one flush for as many frames as come in before it runs.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <functional>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <thread>
#include <utility>
#include <vector>
#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

#include "narrate/core/error.hpp"
#include "narrate/viz/server.hpp"
#include "protocol.hpp"

namespace narrate::viz {
namespace {

// websocketpp's asio config with a smaller incoming message limit (clients send only small JSON)
// and a short close handshake (a client that does not answer a close is dropped after 1 s).
struct Config : websocketpp::config::asio {
  typedef Config type;
  typedef websocketpp::config::asio base;
  typedef base::concurrency_type concurrency_type;
  typedef base::request_type request_type;
  typedef base::response_type response_type;
  typedef base::message_type message_type;
  typedef base::con_msg_manager_type con_msg_manager_type;
  typedef base::endpoint_msg_manager_type endpoint_msg_manager_type;
  typedef base::alog_type alog_type;
  typedef base::elog_type elog_type;
  typedef base::rng_type rng_type;
  struct transport_config : base::transport_config {
    typedef type::concurrency_type concurrency_type;
    typedef type::alog_type alog_type;
    typedef type::elog_type elog_type;
    typedef type::request_type request_type;
    typedef type::response_type response_type;
    typedef websocketpp::transport::asio::basic_socket::endpoint socket_type;
  };
  typedef websocketpp::transport::asio::endpoint<transport_config> transport_type;
  static const std::size_t max_message_size = 1u << 20;
  static const long timeout_open_handshake = 5000;
  static const long timeout_close_handshake = 1000;
};

using WsServer = websocketpp::server<Config>;
using Message = Config::message_type;
using MessagePtr = Message::ptr;
using Hdl = websocketpp::connection_hdl;
using Counter = std::atomic<std::size_t>;
constexpr std::size_t kFrameBookkeeping = sizeof(Message) + 128;

struct Client {
  Hdl hdl;
  std::shared_ptr<Counter> unsent = std::make_shared<Counter>(0);
  // The network thread's own:
  std::map<std::uint32_t, std::uint32_t> subscriptions;  // subscription id -> channel id
  std::set<std::uint32_t> advertised;                    // channel ids this client was told of
  bool closing = false;
};

struct Sink {
  std::shared_ptr<Client> client;
  std::uint32_t subscription;
};

struct Channel {
  ChannelSpec spec;
  std::vector<Sink> sinks;
};

// A frame accepted for a client, waiting for the network thread.
using Outgoing = std::pair<std::shared_ptr<Client>, MessagePtr>;

std::string make_session_id() {
  std::random_device device;
  const auto now = std::chrono::system_clock::now().time_since_epoch();
  char text[64];
  std::snprintf(
      text, sizeof text, "%lld-%08x",
      static_cast<long long>(std::chrono::duration_cast<std::chrono::milliseconds>(now).count()),
      static_cast<unsigned>(device()));
  return text;
}

void atomic_max(std::atomic<long>& target, long value) {
  long current = target.load(std::memory_order_relaxed);
  while (current < value && !target.compare_exchange_weak(current, value)) {
  }
}

}  // namespace

class Server::Impl {
 public:
  explicit Impl(ServerOptions options);
  ~Impl();

  int port() const { return port_; }
  std::uint32_t add_channel(const ChannelSpec& c);
  void remove_channel(std::uint32_t id);
  void publish(std::uint32_t channel, std::uint64_t log_time_ns, const std::uint8_t* data,
               std::size_t size);
  bool subscribed(std::uint32_t channel) const;
  ServerStats stats() const;
  bool wait_until(const std::function<bool()>& done, double timeout_s) const;

 private:
  // Wakes wait_until(): clients or subscriptions may have changed (on the network thread).
  void note_change();
  // Handlers, on the network thread.
  bool on_validate(Hdl hdl);
  void on_open(Hdl hdl);
  void on_close(Hdl hdl);
  void on_message(Hdl hdl, WsServer::message_ptr message);
  void handle_subscribe(const std::shared_ptr<Client>& client, const protocol::Subscribe& request);
  void handle_unsubscribe(Client& client, const protocol::Unsubscribe& request);
  void warn(Client& client, const std::string& message);
  void fail(const std::shared_ptr<Client>& client, const std::string& message);
  void send_text(const Client& client, const std::string& text);
  void advertise_to_all(std::uint32_t id);
  void unadvertise_to_all(std::uint32_t id);
  void flush_outbox();
  void shutdown();
  void run();

  // Removes the client's subscriptions from the channels (under mutex_).
  void drop_sinks(const Client& client);

  const ServerOptions options_;
  const std::string session_id_ = make_session_id();
  WsServer ws_;
  int port_ = 0;
  std::thread thread_;

  mutable std::mutex mutex_;
  std::map<std::uint32_t, Channel> channels_;
  std::uint32_t next_channel_id_ = 1;

  // The network thread's own.
  std::map<Hdl, std::shared_ptr<Client>, std::owner_less<Hdl>> clients_;
  std::set<Hdl, std::owner_less<Hdl>> handshaking_;  // accepted, not open yet
  bool shutting_down_ = false;

  // publish()'s frames, in the order accepted; one flush is posted for the many appended while
  // the network thread was busy (a post can wake it, a system call).
  std::mutex outbox_mutex_;
  std::vector<Outgoing> outbox_;
  bool flush_posted_ = false;

  std::atomic<int> client_count_{0};
  std::atomic<long> sent_{0}, dropped_{0}, protocol_errors_{0}, peak_unsent_{0};

  std::mutex done_mutex_;
  std::condition_variable done_cv_;
  bool done_ = false;

  mutable std::mutex change_mutex_;
  mutable std::condition_variable changed_;
  unsigned long changes_ = 0;  // counts note_change()
};

Server::Impl::Impl(ServerOptions options) : options_(std::move(options)) {
  const std::string where = options_.host + ":" + std::to_string(options_.port);
  if (options_.port < 0 || options_.port > 65535)
    throw InputError("viz server: port " + std::to_string(options_.port) + " of " + where +
                     " is not 0..65535");
  ws_.clear_access_channels(websocketpp::log::alevel::all);
  ws_.clear_error_channels(websocketpp::log::elevel::all);
  websocketpp::lib::error_code ec;
  ws_.init_asio(ec);
  if (ec) throw InputError("viz server: cannot set up " + where + ": " + ec.message());
  ws_.set_reuse_addr(true);
  ws_.set_user_agent("narrate viz");
  ws_.set_socket_init_handler([this](Hdl hdl, asio::ip::tcp::socket& socket) {
    asio::error_code ignored;
    socket.set_option(asio::ip::tcp::no_delay(true), ignored);
    handshaking_.insert(hdl);
  });
  ws_.set_fail_handler([this](Hdl hdl) { handshaking_.erase(hdl); });
  ws_.set_validate_handler([this](Hdl hdl) { return on_validate(hdl); });
  ws_.set_open_handler([this](Hdl hdl) { on_open(hdl); });
  ws_.set_close_handler([this](Hdl hdl) { on_close(hdl); });
  ws_.set_message_handler(
      [this](Hdl hdl, WsServer::message_ptr message) { on_message(hdl, std::move(message)); });

  ws_.listen(options_.host, std::to_string(options_.port), ec);
  if (ec) throw InputError("viz server: cannot listen on " + where + ": " + ec.message());
  asio::error_code aec;
  const auto local = ws_.get_local_endpoint(aec);
  if (aec)
    throw InputError("viz server: cannot read the port bound for " + where + ": " + aec.message());
  port_ = local.port();
  ws_.start_accept(ec);
  if (ec) throw InputError("viz server: cannot accept on " + where + ": " + ec.message());
  thread_ = std::thread([this] { run(); });
}

Server::Impl::~Impl() {
  if (!thread_.joinable()) return;
  asio::post(ws_.get_io_service(), [this] { shutdown(); });
  // Every connection ends within the close handshake timeout; then run() returns by itself.
  std::unique_lock lock(done_mutex_);
  if (!done_cv_.wait_for(lock, std::chrono::seconds(5), [this] { return done_; })) ws_.stop();
  lock.unlock();
  thread_.join();
}

void Server::Impl::run() {
  for (;;) {
    try {
      ws_.run();
      break;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "narrate viz: server thread: %s\n", e.what());
    }
  }
  std::lock_guard lock(done_mutex_);
  done_ = true;
  done_cv_.notify_all();
}

void Server::Impl::shutdown() {
  shutting_down_ = true;
  websocketpp::lib::error_code ec;
  ws_.stop_listening(ec);
  for (const auto& [hdl, client] : clients_) {
    ws_.close(hdl, websocketpp::close::status::going_away, "server shutting down", ec);
    client->closing = true;
  }
  // Connections still in their handshake end now rather than at its timeout.
  for (const Hdl& hdl : handshaking_) {
    const auto con = ws_.get_con_from_hdl(hdl, ec);
    if (ec) continue;
    asio::error_code ignored;
    con->get_raw_socket().shutdown(asio::ip::tcp::socket::shutdown_both, ignored);
  }
  handshaking_.clear();
}

bool Server::Impl::on_validate(Hdl hdl) {
  const auto con = ws_.get_con_from_hdl(hdl);
  const auto& requested = con->get_requested_subprotocols();
  if (std::find(requested.begin(), requested.end(), protocol::kSubprotocol) != requested.end()) {
    websocketpp::lib::error_code ec;
    con->select_subprotocol(protocol::kSubprotocol, ec);
    return !ec;
  }
  con->set_status(websocketpp::http::status_code::bad_request);
  con->set_body(std::string("this server speaks only the WebSocket subprotocol ") +
                protocol::kSubprotocol + "\n");
  return false;
}

void Server::Impl::on_open(Hdl hdl) {
  handshaking_.erase(hdl);
  for (auto it = handshaking_.begin(); it != handshaking_.end();)  // those gone without a word
    it = it->expired() ? handshaking_.erase(it) : std::next(it);
  auto client = std::make_shared<Client>();
  client->hdl = hdl;
  if (shutting_down_) {
    websocketpp::lib::error_code ec;
    ws_.close(hdl, websocketpp::close::status::going_away, "server shutting down", ec);
    client->closing = true;
  }
  clients_[hdl] = client;
  client_count_++;
  if (client->closing) return;
  std::vector<std::pair<std::uint32_t, ChannelSpec>> channels;
  {
    std::lock_guard lock(mutex_);
    for (const auto& [id, channel] : channels_) channels.emplace_back(id, channel.spec);
  }
  for (const auto& [id, spec] : channels) client->advertised.insert(id);
  send_text(*client, protocol::server_info(options_.name, session_id_));
  send_text(*client, protocol::advertise(channels));
  note_change();
}

void Server::Impl::on_close(Hdl hdl) {
  const auto it = clients_.find(hdl);
  if (it == clients_.end()) return;
  drop_sinks(*it->second);
  clients_.erase(it);
  client_count_--;
  note_change();
}

void Server::Impl::drop_sinks(const Client& client) {
  std::lock_guard lock(mutex_);
  for (const auto& [subscription, channel_id] : client.subscriptions) {
    const auto channel = channels_.find(channel_id);
    if (channel == channels_.end()) continue;
    auto& sinks = channel->second.sinks;
    sinks.erase(std::remove_if(sinks.begin(), sinks.end(),
                               [&](const Sink& s) { return s.client.get() == &client; }),
                sinks.end());
  }
}

void Server::Impl::on_message(Hdl hdl, WsServer::message_ptr message) {
  const auto it = clients_.find(hdl);
  if (it == clients_.end() || it->second->closing) return;
  const std::shared_ptr<Client> client = it->second;
  if (message->get_opcode() != websocketpp::frame::opcode::text) {
    fail(client, protocol::refuse_client_binary(message->get_payload()));
    return;
  }
  protocol::ClientRequest request;
  try {
    request = protocol::parse_client_text(message->get_payload());
  } catch (const InputError& e) {
    fail(client, e.what());
    return;
  }
  if (const auto* subscribe = std::get_if<protocol::Subscribe>(&request)) {
    handle_subscribe(client, *subscribe);
    note_change();
  } else if (const auto* unsubscribe = std::get_if<protocol::Unsubscribe>(&request)) {
    handle_unsubscribe(*client, *unsubscribe);
    note_change();
  } else {
    const auto& unsupported = std::get<protocol::Unsupported>(request);
    warn(*client, "op \"" + unsupported.op + "\" needs capability " + unsupported.capability +
                      ", which this server does not offer; ignored");
  }
}

void Server::Impl::handle_subscribe(const std::shared_ptr<Client>& shared,
                                    const protocol::Subscribe& request) {
  Client& client = *shared;
  std::vector<std::string> warnings;
  {
    std::lock_guard lock(mutex_);
    for (const auto& [subscription, channel_id] : request.subscriptions) {
      if (client.subscriptions.count(subscription)) {
        warnings.push_back("subscription id " + std::to_string(subscription) +
                           " is already in use; subscribe to channel " +
                           std::to_string(channel_id) + " ignored");
        continue;
      }
      const auto channel = channels_.find(channel_id);
      if (channel == channels_.end()) {
        warnings.push_back("channel " + std::to_string(channel_id) +
                           " is not advertised; subscription " + std::to_string(subscription) +
                           " ignored");
        continue;
      }
      auto& sinks = channel->second.sinks;
      if (std::any_of(sinks.begin(), sinks.end(),
                      [&](const Sink& s) { return s.client.get() == &client; })) {
        warnings.push_back("already subscribed to channel " + std::to_string(channel_id) +
                           "; subscription " + std::to_string(subscription) + " ignored");
        continue;
      }
      sinks.push_back(Sink{shared, subscription});
      client.subscriptions[subscription] = channel_id;
    }
  }
  for (const auto& w : warnings) warn(client, w);
}

void Server::Impl::handle_unsubscribe(Client& client, const protocol::Unsubscribe& request) {
  std::vector<std::string> warnings;
  {
    std::lock_guard lock(mutex_);
    for (const std::uint32_t subscription : request.subscription_ids) {
      const auto it = client.subscriptions.find(subscription);
      if (it == client.subscriptions.end()) {
        warnings.push_back("unsubscribe: no subscription " + std::to_string(subscription) +
                           "; ignored");
        continue;
      }
      const auto channel = channels_.find(it->second);
      if (channel != channels_.end()) {
        auto& sinks = channel->second.sinks;
        sinks.erase(std::remove_if(sinks.begin(), sinks.end(),
                                   [&](const Sink& s) {
                                     return s.client.get() == &client &&
                                            s.subscription == subscription;
                                   }),
                    sinks.end());
      }
      client.subscriptions.erase(it);
    }
  }
  for (const auto& w : warnings) warn(client, w);
}

void Server::Impl::warn(Client& client, const std::string& message) {
  protocol_errors_++;
  send_text(client, protocol::status(protocol::Level::warning, message));
}

void Server::Impl::fail(const std::shared_ptr<Client>& client, const std::string& message) {
  protocol_errors_++;
  send_text(*client, protocol::status(protocol::Level::error, message));
  drop_sinks(*client);
  client->subscriptions.clear();
  client->closing = true;
  websocketpp::lib::error_code ec;
  ws_.close(client->hdl, websocketpp::close::status::policy_violation,
            protocol::truncate_utf8(message, 123), ec);
}

void Server::Impl::send_text(const Client& client, const std::string& text) {
  websocketpp::lib::error_code ec;
  ws_.send(client.hdl, text, websocketpp::frame::opcode::text, ec);
}

std::uint32_t Server::Impl::add_channel(const ChannelSpec& c) {
  if (c.topic.empty())
    throw InputError("viz server: a channel needs a topic (schema " +
                     (c.schema_name.empty() ? "unnamed" : c.schema_name) + ")");
  std::uint32_t id;
  {
    std::lock_guard lock(mutex_);
    id = next_channel_id_++;
    channels_[id].spec = c;
  }
  asio::post(ws_.get_io_service(), [this, id] { advertise_to_all(id); });
  return id;
}

void Server::Impl::advertise_to_all(std::uint32_t id) {
  std::vector<std::pair<std::uint32_t, ChannelSpec>> channel;
  {
    std::lock_guard lock(mutex_);
    const auto it = channels_.find(id);
    if (it == channels_.end()) return;  // removed since
    channel.emplace_back(id, it->second.spec);
  }
  const std::string text = protocol::advertise(channel);
  for (const auto& [hdl, client] : clients_) {
    if (client->closing || !client->advertised.insert(id).second) continue;
    send_text(*client, text);
  }
}

void Server::Impl::remove_channel(std::uint32_t id) {
  {
    std::lock_guard lock(mutex_);
    if (channels_.erase(id) == 0) return;
  }
  asio::post(ws_.get_io_service(), [this, id] { unadvertise_to_all(id); });
}

void Server::Impl::unadvertise_to_all(std::uint32_t id) {
  const std::string text = protocol::unadvertise({id});
  for (const auto& [hdl, client] : clients_) {
    for (auto it = client->subscriptions.begin(); it != client->subscriptions.end();)
      it = it->second == id ? client->subscriptions.erase(it) : std::next(it);
    if (client->advertised.erase(id) && !client->closing) send_text(*client, text);
  }
}

void Server::Impl::publish(std::uint32_t channel, std::uint64_t log_time_ns,
                           const std::uint8_t* data, std::size_t size) {
  thread_local std::vector<Sink> sinks;
  sinks.clear();
  {
    std::lock_guard lock(mutex_);
    const auto it = channels_.find(channel);
    if (it == channels_.end() || it->second.sinks.empty()) return;
    sinks = it->second.sinks;
  }
  const std::size_t frame_bytes = protocol::kMessageDataHeaderBytes + size;
  // The WebSocket frame header (server frames are not masked), written here so that websocketpp
  // sends our message object as it is: it is freed once written, which ends its count.
  const std::string ws_header = websocketpp::frame::prepare_header(
      websocketpp::frame::basic_header(websocketpp::frame::opcode::binary, frame_bytes, true,
                                       false),
      websocketpp::frame::extended_header(frame_bytes));
  // Counted: the bytes on the wire and what holds them (the message object, its shared count,
  // the queues' entries), so that many small messages are bounded as well as few large ones.
  const std::size_t wire_bytes = ws_header.size() + frame_bytes + kFrameBookkeeping;

  thread_local std::vector<Outgoing> accepted;
  for (const Sink& sink : sinks) {
    Counter& unsent = *sink.client->unsent;
    const std::size_t before = unsent.fetch_add(wire_bytes);
    if (before >= options_.client_buffer_bytes) {
      unsent.fetch_sub(wire_bytes);
      dropped_++;
      continue;
    }
    atomic_max(peak_unsent_, static_cast<long>(before + wire_bytes));
    MessagePtr message(
        new Message(Message::con_msg_man_ptr(), websocketpp::frame::opcode::binary, frame_bytes),
        [counter = sink.client->unsent, wire_bytes](Message* m) {
          counter->fetch_sub(wire_bytes);
          delete m;
        });
    message->set_header(ws_header);
    std::string& payload = message->get_raw_payload();
    protocol::append_message_data_header(payload, sink.subscription, log_time_ns);
    if (size > 0) payload.append(reinterpret_cast<const char*>(data), size);
    message->set_prepared(true);
    accepted.emplace_back(sink.client, std::move(message));
  }
  sinks.clear();  // no client kept alive by this thread
  if (accepted.empty()) return;
  bool post = false;
  {
    std::lock_guard lock(outbox_mutex_);
    for (auto& frame : accepted) outbox_.push_back(std::move(frame));
    post = !std::exchange(flush_posted_, true);
  }
  accepted.clear();
  if (post) asio::post(ws_.get_io_service(), [this] { flush_outbox(); });
}

void Server::Impl::flush_outbox() {
  thread_local std::vector<Outgoing> frames;
  {
    std::lock_guard lock(outbox_mutex_);
    frames.swap(outbox_);
    flush_posted_ = false;
  }
  for (const auto& [client, message] : frames) {
    websocketpp::lib::error_code ec;
    if (!client->closing) ws_.send(client->hdl, message, ec);
    if (client->closing || ec)
      dropped_++;
    else
      sent_++;
  }
  frames.clear();
}

bool Server::Impl::subscribed(std::uint32_t channel) const {
  std::lock_guard lock(mutex_);
  const auto it = channels_.find(channel);
  return it != channels_.end() && !it->second.sinks.empty();
}

void Server::Impl::note_change() {
  {
    std::lock_guard lock(change_mutex_);
    ++changes_;
  }
  changed_.notify_all();
}

bool Server::Impl::wait_until(const std::function<bool()>& done, double timeout_s) const {
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(timeout_s));
  std::unique_lock lock(change_mutex_);
  for (;;) {
    const unsigned long seen = changes_;
    lock.unlock();  // done() may take the server's own locks
    if (done()) return true;
    lock.lock();
    if (!changed_.wait_until(lock, deadline, [&] { return changes_ != seen; })) {
      lock.unlock();
      return done();
    }
  }
}

ServerStats Server::Impl::stats() const {
  ServerStats s;
  {
    std::lock_guard lock(mutex_);
    for (const auto& [id, channel] : channels_)
      s.subscriptions += static_cast<long>(channel.sinks.size());
  }
  s.clients = client_count_.load();
  s.sent = sent_.load();
  s.dropped = dropped_.load();
  s.protocol_errors = protocol_errors_.load();
  s.peak_unsent_bytes = peak_unsent_.load();
  return s;
}

Server::Server(ServerOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}
Server::~Server() = default;
int Server::port() const { return impl_->port(); }
std::uint32_t Server::add_channel(const ChannelSpec& c) { return impl_->add_channel(c); }
void Server::remove_channel(std::uint32_t id) { impl_->remove_channel(id); }
void Server::publish(std::uint32_t channel, std::uint64_t log_time_ns, const std::uint8_t* data,
                     std::size_t size) {
  impl_->publish(channel, log_time_ns, data, size);
}
bool Server::subscribed(std::uint32_t channel) const { return impl_->subscribed(channel); }
ServerStats Server::stats() const { return impl_->stats(); }
bool Server::wait_until(const std::function<bool()>& done, double timeout_s) const {
  return impl_->wait_until(done, timeout_s);
}

}  // namespace narrate::viz
