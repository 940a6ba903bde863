#pragma once
// The foxglove.websocket.v1 messages the server sends and the client messages it reads, without
// any networking (the server's one websocketpp user is server.cpp).

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "narrate/viz/server.hpp"

namespace narrate::viz::protocol {

inline constexpr const char* kSubprotocol = "foxglove.websocket.v1";

/// Status levels of the `status` message.
enum class Level { info = 0, warning = 1, error = 2 };

/// Server binary opcode of a message data frame; it is followed by the uint32 LE subscription id,
/// the uint64 LE log time in ns and the payload.
inline constexpr std::uint8_t kMessageData = 0x01;
inline constexpr std::size_t kMessageDataHeaderBytes = 1 + 4 + 8;

std::string server_info(const std::string& name, const std::string& session_id);
std::string advertise(const std::vector<std::pair<std::uint32_t, ChannelSpec>>& channels);
std::string unadvertise(const std::vector<std::uint32_t>& channel_ids);
std::string status(Level level, const std::string& message);

/// Appends the 13 bytes that start a message data frame to `out`.
void append_message_data_header(std::string& out, std::uint32_t subscription_id,
                                std::uint64_t log_time_ns);

/// The client's `subscribe`: (subscription id, channel id) pairs, in order.
struct Subscribe {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> subscriptions;
};
/// The client's `unsubscribe`: subscription ids, in order.
struct Unsubscribe {
  std::vector<std::uint32_t> subscription_ids;
};
/// An op of the protocol for a capability this server does not offer (advertise, getParameters,
/// ...): it is ignored with a warning.
struct Unsupported {
  std::string op;
  std::string capability;
};
using ClientRequest = std::variant<Subscribe, Unsubscribe, Unsupported>;

/// Reads a client's text message; throws narrate::InputError naming what is wrong (not JSON, no
/// op, an unknown op, a field missing or of the wrong type).
ClientRequest parse_client_text(std::string_view text);

/// What is wrong with a client's binary message: this server takes none (client message data
/// needs clientPublish, a service call request needs services). Names the opcode.
std::string refuse_client_binary(std::string_view payload);

/// `text` cut to at most `max_bytes` without splitting a UTF-8 sequence (close reasons: 123 bytes).
std::string truncate_utf8(const std::string& text, std::size_t max_bytes);

}  // namespace narrate::viz::protocol
