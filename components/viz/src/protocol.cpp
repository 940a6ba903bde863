#include "protocol.hpp"

#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>

#include "narrate/core/error.hpp"

namespace narrate::viz::protocol {
namespace {

using nlohmann::json;

// Text that came from outside (topics, a client's op) may hold invalid UTF-8: replace, never throw.
std::string dump(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

std::string json_quoted(std::string_view text) {
  return dump(json(truncate_utf8(std::string(text), 64)));
}

std::uint32_t uint32_field(const json& object, const char* key, const std::string& where) {
  const auto it = object.find(key);
  if (it == object.end()) throw InputError(where + " has no \"" + key + "\"");
  if (!it->is_number_unsigned() ||
      it->get<std::uint64_t>() > std::numeric_limits<std::uint32_t>::max())
    throw InputError(where + "." + key + " is " + truncate_utf8(dump(*it), 64) +
                     ", not an unsigned 32-bit integer");
  return static_cast<std::uint32_t>(it->get<std::uint64_t>());
}

const json& array_field(const json& object, const char* key, const std::string& where) {
  const auto it = object.find(key);
  if (it == object.end()) throw InputError(where + " has no \"" + key + "\"");
  if (!it->is_array()) throw InputError(where + "." + key + " is not an array");
  return *it;
}

// The client ops of foxglove.websocket.v1 that need a capability, and that capability.
const char* capability_of(const std::string& op) {
  static const std::pair<const char*, const char*> kOps[] = {
      {"advertise", "clientPublish"},
      {"unadvertise", "clientPublish"},
      {"getParameters", "parameters"},
      {"setParameters", "parameters"},
      {"subscribeParameterUpdates", "parametersSubscribe"},
      {"unsubscribeParameterUpdates", "parametersSubscribe"},
      {"subscribeConnectionGraph", "connectionGraph"},
      {"unsubscribeConnectionGraph", "connectionGraph"},
      {"fetchAsset", "assets"},
  };
  for (const auto& [name, capability] : kOps)
    if (op == name) return capability;
  return nullptr;
}

}  // namespace

std::string server_info(const std::string& name, const std::string& session_id) {
  return dump(json{{"op", "serverInfo"},
                   {"name", name},
                   {"capabilities", json::array()},
                   {"metadata", json::object()},
                   {"sessionId", session_id}});
}

std::string advertise(const std::vector<std::pair<std::uint32_t, ChannelSpec>>& channels) {
  json list = json::array();
  for (const auto& [id, c] : channels)
    list.push_back({{"id", id},
                    {"topic", c.topic},
                    {"encoding", c.encoding},
                    {"schemaName", c.schema_name},
                    {"schema", c.schema},
                    {"schemaEncoding", c.schema_encoding}});
  return dump(json{{"op", "advertise"}, {"channels", std::move(list)}});
}

std::string unadvertise(const std::vector<std::uint32_t>& channel_ids) {
  return dump(json{{"op", "unadvertise"}, {"channelIds", channel_ids}});
}

std::string status(Level level, const std::string& message) {
  return dump(json{{"op", "status"}, {"level", static_cast<int>(level)}, {"message", message}});
}

void append_message_data_header(std::string& out, std::uint32_t subscription_id,
                                std::uint64_t log_time_ns) {
  char bytes[kMessageDataHeaderBytes];
  bytes[0] = static_cast<char>(kMessageData);
  for (int i = 0; i < 4; ++i) bytes[1 + i] = static_cast<char>((subscription_id >> (8 * i)) & 0xff);
  for (int i = 0; i < 8; ++i) bytes[5 + i] = static_cast<char>((log_time_ns >> (8 * i)) & 0xff);
  out.append(bytes, sizeof bytes);
}

ClientRequest parse_client_text(std::string_view text) {
  const json message = json::parse(text.begin(), text.end(), nullptr, false);
  if (message.is_discarded()) throw InputError("text message is not JSON: " + json_quoted(text));
  if (!message.is_object()) throw InputError("text message is JSON but not an object");
  const auto op_it = message.find("op");
  if (op_it == message.end() || !op_it->is_string())
    throw InputError("text message has no string \"op\"");
  const std::string op = op_it->get<std::string>();

  if (op == "subscribe") {
    Subscribe request;
    const json& list = array_field(message, "subscriptions", "subscribe");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string where = "subscribe.subscriptions[" + std::to_string(i) + "]";
      if (!list[i].is_object()) throw InputError(where + " is not an object");
      request.subscriptions.emplace_back(uint32_field(list[i], "id", where),
                                         uint32_field(list[i], "channelId", where));
    }
    return request;
  }
  if (op == "unsubscribe") {
    Unsubscribe request;
    const json& list = array_field(message, "subscriptionIds", "unsubscribe");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const json& id = list[i];
      if (!id.is_number_unsigned() ||
          id.get<std::uint64_t>() > std::numeric_limits<std::uint32_t>::max())
        throw InputError("unsubscribe.subscriptionIds[" + std::to_string(i) + "] is " +
                         truncate_utf8(dump(id), 64) + ", not an unsigned 32-bit integer");
      request.subscription_ids.push_back(static_cast<std::uint32_t>(id.get<std::uint64_t>()));
    }
    return request;
  }
  if (const char* capability = capability_of(op)) return Unsupported{op, capability};
  throw InputError("unknown op " + json_quoted(op));
}

std::string refuse_client_binary(std::string_view payload) {
  if (payload.empty()) return "empty binary message";
  const auto opcode = static_cast<unsigned char>(payload[0]);
  char hex[8];
  std::snprintf(hex, sizeof hex, "0x%02x", opcode);
  if (opcode == 0x01)
    return std::string("binary opcode ") + hex +
           " (client message data) needs capability clientPublish, which this server does not "
           "offer";
  if (opcode == 0x02)
    return std::string("binary opcode ") + hex +
           " (service call request) needs capability services, which this server does not offer";
  return std::string("unknown binary opcode ") + hex;
}

std::string truncate_utf8(const std::string& text, std::size_t max_bytes) {
  if (text.size() <= max_bytes) return text;
  std::size_t end = max_bytes;
  // Back up over continuation bytes (10xxxxxx) so that no sequence is cut.
  while (end > 0 && (static_cast<unsigned char>(text[end]) & 0xc0) == 0x80) --end;
  return text.substr(0, end);
}

}  // namespace narrate::viz::protocol
