// narrate viz: the Foxglove WebSocket server (components/viz) against the official client
// (@foxglove/ws-protocol with the ROS 2 message decoders, tests/npm/viz_client.mjs) and against
// raw sockets in this test that speak the WebSocket framing themselves: what it advertises and
// sends, bad clients closed, stalled ones skipped with bounded memory, clean shutdown.

#include <arpa/inet.h>
#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <future>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "narrate/core/error.hpp"
#include "narrate/viz/server.hpp"
#include "protocol.hpp"  // components/viz/src

extern char** environ;

namespace narrate::viz {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// ---------------------------------------------------------------------------------------------
// Messages: ros2msg schemas as rosbag2 writes them and hand-made CDR (little endian, XCDR1).

const char* kJointStateSchema =
    "std_msgs/Header header\n"
    "string[] name\n"
    "float64[] position\n"
    "float64[] velocity\n"
    "float64[] effort\n"
    "\n"
    "================================================================================\n"
    "MSG: std_msgs/Header\n"
    "builtin_interfaces/Time stamp\n"
    "string frame_id\n"
    "\n"
    "================================================================================\n"
    "MSG: builtin_interfaces/Time\n"
    "int32 sec\n"
    "uint32 nanosec\n";
const char* kStringSchema = "string data\n";
const char* kBlobSchema = "uint32 seq\nuint8[] data\n";

ChannelSpec joint_states_channel() {
  return {"/joint_states", "cdr", "sensor_msgs/msg/JointState", kJointStateSchema, "ros2msg"};
}
ChannelSpec chatter_channel() {
  return {"/chatter", "cdr", "std_msgs/msg/String", kStringSchema, "ros2msg"};
}
ChannelSpec blob_channel() {
  return {"/blob", "cdr", "narrate_test/msg/Blob", kBlobSchema, "ros2msg"};
}

class Cdr {
 public:
  Cdr() : bytes_{0x00, 0x01, 0x00, 0x00} {}  // encapsulation: CDR, little endian
  void u32(std::uint32_t v) { put(&v, 4); }
  void i32(std::int32_t v) { put(&v, 4); }
  void f64(double v) { put(&v, 8); }
  void str(const std::string& s) {
    u32(static_cast<std::uint32_t>(s.size() + 1));
    bytes_.insert(bytes_.end(), s.begin(), s.end());
    bytes_.push_back(0);
  }
  const std::vector<std::uint8_t>& bytes() const { return bytes_; }

 private:
  void put(const void* v, std::size_t n) {  // aligned to its size, counted after the 4-byte header
    while ((bytes_.size() - 4) % n != 0) bytes_.push_back(0);
    const auto* p = static_cast<const std::uint8_t*>(v);
    bytes_.insert(bytes_.end(), p, p + n);  // x86-64 and aarch64 are little endian
  }
  std::vector<std::uint8_t> bytes_;
};

// The joint state published as number k.
struct JointSample {
  std::int32_t sec;
  std::uint32_t nanosec;
  std::vector<std::string> name{"shoulder", "elbow", "wrist"};
  std::vector<double> position, velocity, effort;
};
JointSample joint_sample(int k) {
  JointSample s;
  s.sec = 100 + k;
  s.nanosec = 1000u * static_cast<std::uint32_t>(k) + 7u;
  for (int j = 0; j < 3; ++j) {
    s.position.push_back(0.1 * k + 0.25 * j - 1.0 / 3.0);
    s.velocity.push_back(-1e-3 * k * (j + 1));
  }
  return s;  // effort stays empty
}
std::vector<std::uint8_t> encode(const JointSample& s) {
  Cdr c;
  c.i32(s.sec);
  c.u32(s.nanosec);
  c.str("base_link");
  c.u32(static_cast<std::uint32_t>(s.name.size()));
  for (const auto& n : s.name) c.str(n);
  for (const auto* v : {&s.position, &s.velocity, &s.effort}) {
    c.u32(static_cast<std::uint32_t>(v->size()));
    for (double x : *v) c.f64(x);
  }
  return c.bytes();
}
std::string chatter_text(int k) { return "hello " + std::to_string(k) + " from narrate"; }
std::vector<std::uint8_t> encode_string(const std::string& s) {
  Cdr c;
  c.str(s);
  return c.bytes();
}
std::uint8_t blob_byte(std::uint32_t seq, std::size_t j) {
  return static_cast<std::uint8_t>((seq * 7 + j) & 0xff);
}
std::vector<std::uint8_t> encode_blob(std::uint32_t seq, std::size_t n) {
  Cdr c;
  c.u32(seq);
  c.u32(static_cast<std::uint32_t>(n));
  std::vector<std::uint8_t> out = c.bytes();  // uint8 items need no alignment
  const std::size_t at = out.size();
  out.resize(at + n);
  for (std::size_t j = 0; j < n; ++j) out[at + j] = blob_byte(seq, j);
  return out;
}

constexpr std::uint64_t kTime0 = 1'700'000'000'123'456'789ull;  // beyond 2^53: a bigint in JS

void publish(Server& server, std::uint32_t channel, std::uint64_t t,
             const std::vector<std::uint8_t>& b) {
  server.publish(channel, t, b.data(), b.size());
}

// ---------------------------------------------------------------------------------------------
// Waiting with a deadline, child processes, raw sockets.

// A child process whose stdout is read through a pipe (stderr goes to the test's).
class Child {
 public:
  explicit Child(const std::vector<std::string>& argv) {
    int fds[2];
    if (pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error("pipe2 failed");
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[1], 1);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    const int rc = posix_spawn(&pid_, argv[0].c_str(), &actions, nullptr, args.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    close(fds[1]);
    out_fd_ = fds[0];
    fcntl(out_fd_, F_SETFL, O_NONBLOCK);
    if (rc != 0) {
      pid_ = -1;
      throw std::runtime_error("cannot start " + argv[0] + ": " + std::strerror(rc));
    }
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  ~Child() {
    if (pid_ > 0 && !exit_code_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (out_fd_ >= 0) close(out_fd_);
  }

  /// Reads what is there (waiting up to `timeout` for output); true once the child has exited
  /// and its output is all read.
  bool poll_exit(std::chrono::milliseconds timeout = 0ms) {
    if (exit_code_) return true;
    if (!eof_) {
      pollfd p{out_fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(timeout.count())) > 0) {
        char buf[65536];
        for (;;) {
          const ssize_t n = read(out_fd_, buf, sizeof buf);
          if (n > 0) {
            out_.append(buf, static_cast<std::size_t>(n));
            continue;
          }
          if (n == 0) eof_ = true;
          break;
        }
      }
    }
    if (!eof_) return false;
    int status = 0;
    if (waitpid(pid_, &status, 0) != pid_) return false;
    exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    return true;
  }
  /// The exit code, or nullopt if it is still running after `timeout`.
  std::optional<int> wait(std::chrono::milliseconds timeout = 30s) {
    const auto deadline = Clock::now() + timeout;
    while (!poll_exit(20ms))
      if (Clock::now() > deadline) return std::nullopt;
    return exit_code_;
  }
  bool running() { return !poll_exit(); }
  const std::string& out() const { return out_; }
  json out_json() const { return json::parse(out_, nullptr, false); }

 private:
  pid_t pid_ = -1;
  int out_fd_ = -1;
  bool eof_ = false;
  std::optional<int> exit_code_;
  std::string out_;
};

std::string npm_dir() { return NARRATE_NPM_DIR; }

std::unique_ptr<Child> viz_client(const std::vector<std::string>& args) {
  std::vector<std::string> argv{NARRATE_NODE, npm_dir() + "/viz_client.mjs"};
  argv.insert(argv.end(), args.begin(), args.end());
  return std::make_unique<Child>(argv);
}

std::string url_of(const Server& s) { return "ws://127.0.0.1:" + std::to_string(s.port()); }

// Waits until every channel has a subscriber, failing early if the client has gone.
::testing::AssertionResult wait_subscribed(const Server& server,
                                           const std::vector<std::uint32_t>& channels,
                                           Child& client) {
  const bool ok = server.wait_until(
      [&] {
        if (!client.running()) return true;
        for (auto c : channels)
          if (!server.subscribed(c)) return false;
        return true;
      },
      20.0);
  if (!client.running())
    return ::testing::AssertionFailure() << "the client ended before subscribing: " << client.out();
  if (!ok) return ::testing::AssertionFailure() << "no subscription within 20 s";
  return ::testing::AssertionSuccess();
}

struct Frame {
  int opcode;  // 1 text, 2 binary, 8 close
  std::string payload;
};

// A WebSocket client over a plain TCP socket: the handshake and frames written here.
class RawClient {
 public:
  /// receive_buffer > 0: a small SO_RCVBUF, so that a client that never reads stalls early.
  explicit RawClient(int port, int receive_buffer = 0) {
    fd_ = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (receive_buffer > 0)
      setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &receive_buffer, sizeof receive_buffer);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  }
  RawClient(const RawClient&) = delete;
  RawClient& operator=(const RawClient&) = delete;
  ~RawClient() { close(fd_); }
  bool connected() const { return connected_; }

  /// Sends the upgrade request (with Sec-WebSocket-Protocol when `protocols` is given) and
  /// returns the response's status line and headers ("" if none came within 10 s).
  std::string handshake(const std::optional<std::string>& protocols) {
    std::string request =
        "GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
        "Sec-WebSocket-Key: bmFycmF0ZSB0ZXN0IGtleQ==\r\nSec-WebSocket-Version: 13\r\n";
    if (protocols) request += "Sec-WebSocket-Protocol: " + *protocols + "\r\n";
    request += "\r\n";
    if (!send_all(request)) return "";
    const auto deadline = Clock::now() + 10s;
    for (;;) {
      const auto end = buffer_.find("\r\n\r\n");
      if (end != std::string::npos) {
        std::string head = buffer_.substr(0, end + 2);
        buffer_.erase(0, end + 4);
        return head;
      }
      if (!receive(deadline)) return "";
    }
  }
  bool send_text(const std::string& text) { return send_all(masked_frame(0x1, text)); }
  bool send_binary(const std::string& bytes) { return send_all(masked_frame(0x2, bytes)); }

  /// The next frame from the server, or nullopt at the end of the stream or after `timeout`.
  std::optional<Frame> read_frame(std::chrono::milliseconds timeout = 10s) {
    const auto deadline = Clock::now() + timeout;
    for (;;) {
      if (auto f = take_frame()) return f;
      if (!receive(deadline)) return std::nullopt;
    }
  }
  /// The next text frame as JSON, skipping nothing: a frame that is not text is a failure.
  json read_json(std::chrono::milliseconds timeout = 10s) {
    const auto f = read_frame(timeout);
    if (!f || f->opcode != 1) return json();
    return json::parse(f->payload, nullptr, false);
  }
  /// Reads (and discards) until the server closes the stream; false after `timeout`.
  bool reads_to_end(std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (receive(deadline)) buffer_.clear();
    return eof_;
  }

 private:
  static std::string masked_frame(int opcode, const std::string& payload) {
    std::string f;
    f.push_back(static_cast<char>(0x80 | opcode));
    const std::size_t n = payload.size();
    if (n < 126) {
      f.push_back(static_cast<char>(0x80 | n));
    } else if (n <= 0xffff) {
      f.push_back(static_cast<char>(0x80 | 126));
      f.push_back(static_cast<char>(n >> 8));
      f.push_back(static_cast<char>(n & 0xff));
    } else {
      f.push_back(static_cast<char>(0x80 | 127));
      for (int i = 7; i >= 0; --i) f.push_back(static_cast<char>((n >> (8 * i)) & 0xff));
    }
    const unsigned char mask[4] = {0x37, 0xfa, 0x21, 0x3d};
    f.append(reinterpret_cast<const char*>(mask), 4);
    for (std::size_t i = 0; i < n; ++i) f.push_back(static_cast<char>(payload[i] ^ mask[i % 4]));
    return f;
  }
  bool send_all(const std::string& bytes) {
    std::size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n = ::send(fd_, bytes.data() + done, bytes.size() - done, MSG_NOSIGNAL);
      if (n <= 0) return false;
      done += static_cast<std::size_t>(n);
    }
    return true;
  }
  // Reads once (waiting until `deadline`); false at the end of the stream or on timeout.
  bool receive(Clock::time_point deadline) {
    if (eof_) return false;
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0) return false;
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) return false;
    char buf[65536];
    const ssize_t n = recv(fd_, buf, sizeof buf, 0);
    if (n <= 0) {
      eof_ = true;
      return false;
    }
    buffer_.append(buf, static_cast<std::size_t>(n));
    return true;
  }
  std::optional<Frame> take_frame() {
    const auto* b = reinterpret_cast<const unsigned char*>(buffer_.data());
    if (buffer_.size() < 2) return std::nullopt;
    std::size_t header = 2;
    std::uint64_t n = b[1] & 0x7f;
    if (n == 126) {
      header = 4;
      if (buffer_.size() < header) return std::nullopt;
      n = (std::uint64_t{b[2]} << 8) | b[3];
    } else if (n == 127) {
      header = 10;
      if (buffer_.size() < header) return std::nullopt;
      n = 0;
      for (int i = 0; i < 8; ++i) n = (n << 8) | b[2 + i];
    }
    if (buffer_.size() < header + n) return std::nullopt;
    Frame f{b[0] & 0x0f, buffer_.substr(header, n)};
    buffer_.erase(0, header + n);
    return f;
  }

  int fd_ = -1;
  bool connected_ = false;
  bool eof_ = false;
  std::string buffer_;
};

std::string le_bytes(std::uint64_t v, int n) {
  std::string s;
  for (int i = 0; i < n; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
  return s;
}

long rss_kib() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  return -1;
}

ServerOptions any_port(const std::string& name = "narrate-test") {
  ServerOptions o;
  o.port = 0;
  o.name = name;
  return o;
}

// The official client's tests need tests/npm/node_modules.
class VizNode : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(std::filesystem::exists(npm_dir() + "/node_modules/@foxglove/ws-protocol") &&
                std::filesystem::exists(npm_dir() + "/node_modules/ws"))
        << npm_dir() << "/node_modules is missing: run `make npm-deps`";
  }
};

// ---------------------------------------------------------------------------------------------
// The protocol's messages, without a network.

TEST(VizProtocol, ReadsSubscribeAndUnsubscribe) {
  const auto s = protocol::parse_client_text(
      R"({"op":"subscribe","subscriptions":[{"id":0,"channelId":3},{"id":4294967295,"channelId":1}]})");
  ASSERT_TRUE(std::holds_alternative<protocol::Subscribe>(s));
  const auto& list = std::get<protocol::Subscribe>(s).subscriptions;
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0], std::make_pair(0u, 3u));
  EXPECT_EQ(list[1], std::make_pair(4294967295u, 1u));
  const auto u = protocol::parse_client_text(R"({"op":"unsubscribe","subscriptionIds":[2,9]})");
  ASSERT_TRUE(std::holds_alternative<protocol::Unsubscribe>(u));
  EXPECT_EQ(std::get<protocol::Unsubscribe>(u).subscription_ids,
            (std::vector<std::uint32_t>{2, 9}));
  const auto a = protocol::parse_client_text(R"({"op":"getParameters","parameterNames":[]})");
  ASSERT_TRUE(std::holds_alternative<protocol::Unsupported>(a));
  EXPECT_EQ(std::get<protocol::Unsupported>(a).capability, "parameters");
}

std::string refusal(const std::string& text) {
  try {
    protocol::parse_client_text(text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(VizProtocol, RefusesMalformedClientTextNamingWhatIsWrong) {
  EXPECT_THAT(refusal("not json at all"), HasSubstr("not JSON"));
  EXPECT_THAT(refusal("[1,2]"), HasSubstr("not an object"));
  EXPECT_THAT(refusal(R"({"subscriptions":[]})"), HasSubstr("no string \"op\""));
  EXPECT_THAT(refusal(R"({"op":"launchRockets"})"), HasSubstr("unknown op \"launchRockets\""));
  EXPECT_THAT(refusal(R"({"op":"subscribe"})"), HasSubstr("subscribe has no \"subscriptions\""));
  EXPECT_THAT(refusal(R"({"op":"subscribe","subscriptions":[{"id":1}]})"),
              HasSubstr("subscribe.subscriptions[0] has no \"channelId\""));
  EXPECT_THAT(refusal(R"({"op":"subscribe","subscriptions":[{"id":-1,"channelId":1}]})"),
              HasSubstr("subscriptions[0].id is -1, not an unsigned 32-bit integer"));
  EXPECT_THAT(refusal(R"({"op":"subscribe","subscriptions":[{"id":4294967296,"channelId":1}]})"),
              HasSubstr("4294967296"));
  EXPECT_THAT(refusal(R"({"op":"unsubscribe","subscriptionIds":[1,"2"]})"),
              HasSubstr("subscriptionIds[1] is \"2\""));
  EXPECT_THAT(protocol::refuse_client_binary(std::string("\x01\0\0\0\0", 5)),
              HasSubstr("clientPublish"));
  EXPECT_THAT(protocol::refuse_client_binary("\x7f"), HasSubstr("unknown binary opcode 0x7f"));
}

TEST(VizProtocol, CutsCloseReasonsOnCharacterBoundaries) {
  EXPECT_EQ(protocol::truncate_utf8("abc", 5), "abc");
  EXPECT_EQ(protocol::truncate_utf8("ab\xc3\xa9z", 3), "ab");  // never half of "é"
  EXPECT_EQ(protocol::truncate_utf8("ab\xc3\xa9z", 4), "ab\xc3\xa9");
}

// ---------------------------------------------------------------------------------------------
// The server, byte for byte, against a raw client.

TEST(VizServer, SendsServerInfoAdvertiseAndMessageDataFrames) {
  Server server(any_port("byte-test"));
  const std::uint32_t js = server.add_channel(joint_states_channel());
  RawClient c(server.port());
  ASSERT_TRUE(c.connected());
  const std::string head = c.handshake("foxglove.websocket.v1");
  EXPECT_THAT(head, HasSubstr("HTTP/1.1 101"));
  EXPECT_THAT(head, HasSubstr("Sec-WebSocket-Protocol: foxglove.websocket.v1\r\n"));

  const json info = c.read_json();
  EXPECT_EQ(info.value("op", ""), "serverInfo") << info.dump();
  EXPECT_EQ(info.value("name", ""), "byte-test");
  EXPECT_EQ(info.at("capabilities"), json::array());
  EXPECT_TRUE(info.at("metadata").is_object());
  EXPECT_FALSE(info.value("sessionId", "").empty());
  EXPECT_TRUE(!info.contains("supportedEncodings") || info["supportedEncodings"] == json::array());

  const json advertise = c.read_json();
  EXPECT_EQ(advertise, (json{{"op", "advertise"},
                             {"channels",
                              {{{"id", js},
                                {"topic", "/joint_states"},
                                {"encoding", "cdr"},
                                {"schemaName", "sensor_msgs/msg/JointState"},
                                {"schema", kJointStateSchema},
                                {"schemaEncoding", "ros2msg"}}}}}));

  // A channel added later is advertised on its own.
  const std::uint32_t chatter = server.add_channel(chatter_channel());
  EXPECT_NE(chatter, js);
  const json later = c.read_json();
  ASSERT_EQ(later.value("op", ""), "advertise") << later.dump();
  ASSERT_EQ(later["channels"].size(), 1u);
  EXPECT_EQ(later["channels"][0]["id"], chatter);
  EXPECT_EQ(later["channels"][0]["topic"], "/chatter");

  ASSERT_TRUE(c.send_text(R"({"op":"subscribe","subscriptions":[{"id":7,"channelId":)" +
                          std::to_string(js) + "}]}"));
  ASSERT_TRUE(server.wait_until([&] { return server.subscribed(js); }, 20.0));
  EXPECT_FALSE(server.subscribed(chatter));
  EXPECT_EQ(server.stats().subscriptions, 1);
  EXPECT_EQ(server.stats().clients, 1);

  const std::vector<std::uint8_t> payload{9, 8, 7, 0, 255};
  publish(server, chatter, 5, payload);  // nobody subscribed: nothing sent
  publish(server, js, 0x0102030405060708ull, payload);
  const auto frame = c.read_frame();
  ASSERT_TRUE(frame);
  EXPECT_EQ(frame->opcode, 2);
  EXPECT_EQ(frame->payload, std::string("\x01", 1) + le_bytes(7, 4) +
                                le_bytes(0x0102030405060708ull, 8) +
                                std::string(payload.begin(), payload.end()));
  EXPECT_EQ(server.stats().sent, 1);

  // A subscribe naming a channel that does not exist: a warning naming it; the client stays.
  ASSERT_TRUE(c.send_text(R"({"op":"subscribe","subscriptions":[{"id":8,"channelId":999}]})"));
  const json warning = c.read_json();
  EXPECT_EQ(warning.value("op", ""), "status") << warning.dump();
  EXPECT_EQ(warning.value("level", -1), 1);
  EXPECT_THAT(warning.value("message", ""), HasSubstr("channel 999"));
  EXPECT_EQ(server.stats().protocol_errors, 1);

  ASSERT_TRUE(c.send_text(R"({"op":"unsubscribe","subscriptionIds":[7]})"));
  ASSERT_TRUE(server.wait_until([&] { return !server.subscribed(js); }, 20.0));
  publish(server, js, 1, payload);  // unsubscribed: nothing sent

  // Removing a channel unadvertises it and ends its subscriptions.
  ASSERT_TRUE(c.send_text(R"({"op":"subscribe","subscriptions":[{"id":9,"channelId":)" +
                          std::to_string(chatter) + "}]}"));
  ASSERT_TRUE(server.wait_until([&] { return server.subscribed(chatter); }, 20.0));
  server.remove_channel(chatter);
  EXPECT_FALSE(server.subscribed(chatter));
  publish(server, chatter, 2, payload);
  const json gone = c.read_json();
  EXPECT_EQ(gone, (json{{"op", "unadvertise"}, {"channelIds", {chatter}}}));
  EXPECT_EQ(server.stats().sent, 1);
  EXPECT_EQ(server.stats().subscriptions, 0);
  EXPECT_EQ(server.stats().dropped, 0);
}

TEST(VizServer, RefusesConnectionsWithoutTheSubprotocol) {
  Server server(any_port());
  for (const std::optional<std::string>& protocols :
       {std::optional<std::string>(), std::optional<std::string>("mqtt"),
        std::optional<std::string>("foxglove.websocket.v2")}) {
    RawClient c(server.port());
    ASSERT_TRUE(c.connected());
    const std::string head = c.handshake(protocols);
    EXPECT_THAT(head, HasSubstr("HTTP/1.1 400")) << protocols.value_or("(no subprotocol)");
    EXPECT_TRUE(c.reads_to_end(10s)) << "the refused connection stays open";
  }
  EXPECT_EQ(server.stats().clients, 0);
  // One of several offered is enough; the server selects it.
  RawClient c(server.port());
  const std::string head = c.handshake("chat, foxglove.websocket.v1");
  EXPECT_THAT(head, HasSubstr("HTTP/1.1 101"));
  EXPECT_THAT(head, HasSubstr("Sec-WebSocket-Protocol: foxglove.websocket.v1\r\n"));
  EXPECT_TRUE(server.wait_until([&] { return server.stats().clients == 1; }, 20.0));
}

TEST(VizServer, ATakenPortIsAnInputErrorNamingIt) {
  Server first(any_port());
  // With no client nothing changes: a wait for one gives up after its timeout.
  EXPECT_FALSE(first.wait_until([&] { return first.stats().clients > 0; }, 0.05));
  ServerOptions o;
  o.port = first.port();
  try {
    Server second(o);
    FAIL() << "a second server listens on the same port";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("127.0.0.1:" + std::to_string(first.port())));
  }
  o.host = "203.0.113.9";  // TEST-NET-3: not an address of this machine
  o.port = 0;
  try {
    Server third(o);
    FAIL() << "listens on an address that is not this machine's";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("203.0.113.9:0"));
  }
  EXPECT_THROW(first.add_channel(ChannelSpec{}), InputError);  // no topic
}

TEST(VizServer, PublishesFromManyThreadsInOrderPerThread) {
  ServerOptions o = any_port();
  o.client_buffer_bytes = 64u << 20;  // nothing dropped here
  Server server(o);
  const std::uint32_t ch = server.add_channel(chatter_channel());
  RawClient c(server.port());
  ASSERT_THAT(c.handshake("foxglove.websocket.v1"), HasSubstr("101"));
  ASSERT_EQ(c.read_json().value("op", ""), "serverInfo");
  ASSERT_EQ(c.read_json().value("op", ""), "advertise");
  ASSERT_TRUE(c.send_text(R"({"op":"subscribe","subscriptions":[{"id":3,"channelId":)" +
                          std::to_string(ch) + "}]}"));
  ASSERT_TRUE(server.wait_until([&] { return server.subscribed(ch); }, 20.0));

  constexpr int kThreads = 4, kEach = 500;
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t)
    threads.emplace_back([&, t] {
      for (std::uint32_t k = 0; k < kEach; ++k) {
        const std::uint8_t bytes[8] = {static_cast<std::uint8_t>(t),
                                       static_cast<std::uint8_t>(k & 0xff),
                                       static_cast<std::uint8_t>(k >> 8)};
        server.publish(ch, k, bytes, sizeof bytes);
      }
    });
  std::vector<int> next(kThreads, 0);
  int received = 0;
  for (; received < kThreads * kEach; ++received) {
    const auto f = c.read_frame();
    if (!f || f->opcode != 2 || f->payload.size() != 13 + 8) break;
    const int t = static_cast<unsigned char>(f->payload[13]);
    const int k = static_cast<unsigned char>(f->payload[14]) |
                  (static_cast<unsigned char>(f->payload[15]) << 8);
    if (t >= kThreads || k != next[t]) break;
    ++next[t];
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(received, kThreads * kEach) << "a frame was lost or out of its thread's order";
  EXPECT_EQ(server.stats().sent, kThreads * kEach);
  EXPECT_EQ(server.stats().dropped, 0);
}

// ---------------------------------------------------------------------------------------------
// The official client.

TEST_F(VizNode, TheFoxgloveClientDecodesWhatWasPublished) {
  Server server(any_port("narrate-test"));
  const std::uint32_t js = server.add_channel(joint_states_channel());
  const std::uint32_t chatter = server.add_channel(chatter_channel());
  constexpr int kCount = 5;
  auto client = viz_client({"--url", url_of(server), "--subscribe", "/joint_states,/chatter",
                            "--count", std::to_string(kCount)});
  ASSERT_TRUE(wait_subscribed(server, {js, chatter}, *client));

  // Published until the client has its messages (none dropped: so the first five arrive).
  const auto deadline = Clock::now() + 30s;
  int k = 0;
  for (; client->running() && Clock::now() < deadline; ++k) {
    publish(server, js, kTime0 + k, encode(joint_sample(k)));
    publish(server, chatter, kTime0 + 1000 + k, encode_string(chatter_text(k)));
    client->poll_exit(5ms);
  }
  ASSERT_EQ(client->wait(), 0) << client->out();
  EXPECT_GE(k, kCount);
  EXPECT_EQ(server.stats().dropped, 0);

  const json out = client->out_json();
  ASSERT_TRUE(out.is_object()) << client->out();
  EXPECT_EQ(out["errors"], json::array());
  EXPECT_EQ(out["statuses"], json::array());
  EXPECT_EQ(out["serverInfo"]["name"], "narrate-test");
  EXPECT_EQ(out["serverInfo"]["capabilities"], json::array());
  ASSERT_EQ(out["channels"].size(), 2u);
  for (const json& c : out["channels"]) {
    const bool is_js = c["id"] == js;
    EXPECT_EQ(c["topic"], is_js ? "/joint_states" : "/chatter");
    EXPECT_EQ(c["encoding"], "cdr");
    EXPECT_EQ(c["schemaName"], is_js ? "sensor_msgs/msg/JointState" : "std_msgs/msg/String");
    EXPECT_EQ(c["schema"], is_js ? kJointStateSchema : kStringSchema);
    EXPECT_EQ(c["schemaEncoding"], "ros2msg");
  }

  const json& joints = out["messages"]["/joint_states"];
  ASSERT_EQ(joints.size(), static_cast<std::size_t>(kCount));
  for (int i = 0; i < kCount; ++i) {
    SCOPED_TRACE("joint state " + std::to_string(i));
    const JointSample want = joint_sample(i);
    const json& m = joints[i]["message"];
    EXPECT_EQ(joints[i]["timestamp"], std::to_string(kTime0 + i));
    EXPECT_EQ(m["header"]["stamp"]["sec"], want.sec);
    // The decoder reads builtin_interfaces/Time as its time primitive: {sec, nsec}.
    EXPECT_EQ(m["header"]["stamp"]["nsec"], want.nanosec);
    EXPECT_EQ(m["header"]["frame_id"], "base_link");
    EXPECT_EQ(m["name"], json(want.name));
    EXPECT_EQ(m["position"].get<std::vector<double>>(), want.position);  // exact: shortest repr
    EXPECT_EQ(m["velocity"].get<std::vector<double>>(), want.velocity);
    EXPECT_EQ(m["effort"], json::array());
  }
  const json& strings = out["messages"]["/chatter"];
  ASSERT_EQ(strings.size(), static_cast<std::size_t>(kCount));
  for (int i = 0; i < kCount; ++i) {
    EXPECT_EQ(strings[i]["timestamp"], std::to_string(kTime0 + 1000 + i));
    EXPECT_EQ(strings[i]["message"]["data"], chatter_text(i));
  }
}

TEST_F(VizNode, AGarbageClientIsClosedWhileAWellBehavedOneKeepsReceiving) {
  Server server(any_port());
  const std::uint32_t chatter = server.add_channel(chatter_channel());
  constexpr int kBefore = 10, kDuring = 20, kTotal = 30;
  auto good = viz_client({"--url", url_of(server), "--subscribe", "/chatter", "--count",
                          std::to_string(kTotal), "--timeout-ms", "60000"});
  ASSERT_TRUE(wait_subscribed(server, {chatter}, *good));
  int k = 0;
  for (; k < kBefore; ++k) publish(server, chatter, kTime0 + k, encode_string(chatter_text(k)));

  auto garbage = viz_client({"--url", url_of(server), "--garbage", "--timeout-ms", "10000"});
  // While the garbage client runs, the good one is sent more (at most up to kDuring).
  while (!garbage->poll_exit(5ms)) {
    if (k >= kDuring) continue;
    publish(server, chatter, kTime0 + k, encode_string(chatter_text(k)));
    ++k;
  }
  ASSERT_EQ(garbage->wait(), 0) << garbage->out();
  EXPECT_TRUE(good->running()) << good->out();
  for (; k < kTotal; ++k) publish(server, chatter, kTime0 + k, encode_string(chatter_text(k)));
  ASSERT_EQ(good->wait(), 0) << good->out();

  const json cases = garbage->out_json();
  ASSERT_TRUE(cases.is_array()) << garbage->out();
  ASSERT_EQ(cases.size(), 5u) << garbage->out();
  const std::map<std::string, std::string> named = {{"not json", "not JSON"},
                                                    {"unknown op", "frobnicate"},
                                                    {"binary opcode", "0x7f"},
                                                    {"malformed subscribe", "subscriptions"},
                                                    {"unknown channel", "not an object"}};
  for (const json& c : cases) {
    const std::string name = c["case"];
    SCOPED_TRACE(name);
    ASSERT_FALSE(c["statuses"].empty()) << c.dump();
    const json& last = c["statuses"].back();
    EXPECT_EQ(last["level"], 2);
    EXPECT_THAT(last["message"].get<std::string>(), HasSubstr(named.at(name)));
    EXPECT_EQ(c["close"]["code"], 1008) << c.dump();
    EXPECT_EQ(c["close"]["reason"], last["message"]);
  }
  // The warning, on a connection that then stayed open for the next (bad) message.
  const json& unknown = cases[4]["statuses"];
  ASSERT_EQ(unknown.size(), 2u) << cases[4].dump();
  EXPECT_EQ(unknown[0]["level"], 1);
  EXPECT_THAT(unknown[0]["message"].get<std::string>(), HasSubstr("channel 4000000000"));

  const json out = good->out_json();
  const json& got = out["messages"]["/chatter"];
  ASSERT_EQ(got.size(), static_cast<std::size_t>(kTotal)) << good->out();
  for (int i = 0; i < kTotal; ++i) EXPECT_EQ(got[i]["message"]["data"], chatter_text(i));
  EXPECT_EQ(out["statuses"], json::array());
  const ServerStats s = server.stats();
  EXPECT_EQ(s.protocol_errors, 6);  // 5 errors, 1 warning
  EXPECT_EQ(s.dropped, 0);
}

TEST_F(VizNode, AStalledClientIsSkippedWithBoundedMemory) {
  ServerOptions o = any_port();
  o.client_buffer_bytes = 1u << 20;
  Server server(o);
  const std::uint32_t blob = server.add_channel(blob_channel());
  constexpr int kCount = 20;
  auto good = viz_client({"--url", url_of(server), "--subscribe", "/blob", "--count",
                          std::to_string(kCount), "--digest", "--timeout-ms", "60000"});
  RawClient stalled(server.port(), 4096);
  ASSERT_THAT(stalled.handshake("foxglove.websocket.v1"), HasSubstr("101"));
  ASSERT_TRUE(stalled.send_text(R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":)" +
                                std::to_string(blob) + "}]}"));
  ASSERT_TRUE(wait_subscribed(server, {blob}, *good));
  ASSERT_TRUE(server.wait_until([&] { return server.stats().subscriptions == 2; }, 20.0));

  // 256 KiB messages: at least 200 MB of them, and on until the good client has its 20.
  constexpr std::size_t kBytes = 256u << 10;
  constexpr std::size_t kAtLeast = 200'000'000;
  const long rss_before = rss_kib();
  long rss_peak = rss_before;
  std::size_t published_bytes = 0;
  long published = 0;
  const auto deadline = Clock::now() + 60s;
  for (std::uint32_t seq = 0;
       (published_bytes < kAtLeast || good->running()) && Clock::now() < deadline; ++seq) {
    const auto cdr = encode_blob(seq, kBytes);
    publish(server, blob, kTime0 + seq, cdr);
    published_bytes += cdr.size();
    ++published;
    if (seq % 64 == 0) rss_peak = std::max(rss_peak, rss_kib());
    good->poll_exit(published_bytes < kAtLeast ? 0ms : 1ms);
  }
  ASSERT_GE(published_bytes, kAtLeast);
  ASSERT_EQ(good->wait(), 0) << good->out().substr(0, 2000);

  const ServerStats s = server.stats();
  // One message: CDR, message data header, WebSocket header, and (under 1 KiB) its bookkeeping.
  const long frame =
      static_cast<long>(kBytes + 8 + 4 + protocol::kMessageDataHeaderBytes + 10 + 1024);
  EXPECT_GT(s.dropped, 0);
  // The stalled client, which holds one subscription of two, was skipped for nearly all of them:
  // what got through to it is what its socket buffers and the limit hold (here < 100 messages).
  EXPECT_GT(s.dropped, published - 100) << "published " << published << ", sent " << s.sent;
  EXPECT_LE(s.peak_unsent_bytes, static_cast<long>(o.client_buffer_bytes) + frame);
#if !defined(__SANITIZE_ADDRESS__)  // AddressSanitizer keeps freed memory (its quarantine)
  EXPECT_LT(rss_peak - rss_before, 100'000) << "KiB of memory grew while publishing 200 MB";
#endif
  // The stalled one is still there, skipped, once the good one has gone.
  EXPECT_TRUE(server.wait_until([&] { return server.stats().clients == 1; }, 20.0));

  const json out = good->out_json();
  const json& got = out["messages"]["/blob"];
  ASSERT_EQ(got.size(), static_cast<std::size_t>(kCount));
  long last_seq = -1;
  for (const json& m : got) {
    const long seq = m["message"]["seq"];
    EXPECT_GT(seq, last_seq);
    last_seq = seq;
    EXPECT_EQ(m["timestamp"], std::to_string(kTime0 + seq));
    EXPECT_EQ(m["message"]["data"]["length"], kBytes);
    std::vector<int> head;
    for (std::size_t j = 0; j < 16; ++j)
      head.push_back(blob_byte(static_cast<std::uint32_t>(seq), j));
    EXPECT_EQ(m["message"]["data"]["head"], json(head));
  }
}

TEST_F(VizNode, DestructionWithClientsConnectedIsClean) {
  auto server = std::make_unique<Server>(any_port());
  const std::uint32_t blob = server->add_channel(blob_channel());
  auto good = viz_client({"--url", url_of(*server), "--subscribe", "/blob", "--count", "100000",
                          "--digest", "--timeout-ms", "60000"});
  RawClient stalled(server->port(), 4096);
  ASSERT_THAT(stalled.handshake("foxglove.websocket.v1"), HasSubstr("101"));
  ASSERT_TRUE(stalled.send_text(R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":)" +
                                std::to_string(blob) + "}]}"));
  ASSERT_TRUE(wait_subscribed(*server, {blob}, *good));
  ASSERT_TRUE(server->wait_until([&] { return server->stats().subscriptions == 2; }, 20.0));
  // The stalled client's queue full, so its close frame waits behind it.
  for (std::uint32_t seq = 0; seq < 64; ++seq)
    publish(*server, blob, seq, encode_blob(seq, 64u << 10));
  RawClient idle(server->port());  // one that has not finished its handshake
  ASSERT_TRUE(idle.connected());

  std::promise<void> destroyed;
  auto done = destroyed.get_future();
  std::thread destroyer([&] {
    server.reset();
    destroyed.set_value();
  });
  if (done.wait_for(10s) != std::future_status::ready) {
    destroyer.detach();
    FAIL() << "~Server() hangs with clients connected";
  }
  destroyer.join();
  ASSERT_EQ(good->wait(), 2) << good->out().substr(0, 2000);  // 2: the server closed it
  const json out = good->out_json();
  EXPECT_EQ(out["result"], "closed");
  EXPECT_EQ(out["close"]["code"], 1001);
  EXPECT_TRUE(stalled.reads_to_end(10s));
  EXPECT_TRUE(idle.reads_to_end(10s));
}

}  // namespace
}  // namespace narrate::viz
