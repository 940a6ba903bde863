#pragma once
// The language module's view of a large language model: chat requests in, text out. Backends:
// any OpenAI-compatible Chat Completions server, the offline rule-based planner, and replay of
// a recorded cassette.

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace narrate::language {

/// An image a chat message shows the model: an encoded image file's bytes and their MIME type.
/// Sent as a base64 data URL (chat_image.hpp); a cassette records its digest only.
struct ChatImage {
  std::string mime_type = "image/png";
  std::vector<std::uint8_t> bytes;  ///< the file's bytes (PNG: the signature first)
};

/// One chat message ("system", "user" or "assistant"), with the images it shows (with --vision
/// the Task Planner's user messages carry the front camera's view; other messages none).
struct ChatMessage {
  std::string role;
  std::string content;
  std::vector<ChatImage> images = {};
};

/// A request to the model; `purpose` ("tp", "od") tells recordings and the offline planner
/// which block is asking.
struct ChatRequest {
  std::string purpose;
  std::vector<ChatMessage> messages;
  double temperature = 0.0;
  int max_tokens = 1500;
};

/// The model's answer.
struct ChatResponse {
  std::string content;
  std::string model;
  double latency_s = 0.0;
  int attempts = 1;  ///< HTTP attempts it took (retries on 429/5xx/timeouts)
};

/// Why a request failed; the message says what to do about it.
class LlmError : public std::runtime_error {
 public:
  enum class Kind {
    Unauthorized,
    UnknownModel,
    Connection,
    Timeout,
    RateLimited,
    Server,
    BadResponse,
    Replay,
    NotUnderstood,
    Other
  };
  LlmError(Kind kind, const std::string& message) : std::runtime_error(message), kind_(kind) {}
  Kind kind() const { return kind_; }

 private:
  Kind kind_;
};

/// A source of chat completions.
class LlmBackend {
 public:
  virtual ~LlmBackend() = default;
  /// Throws LlmError.
  virtual ChatResponse complete(const ChatRequest& request) = 0;
  /// "openai:<model>@<url>", "offline", "replay:<file>", for logs and results.
  virtual std::string describe() const = 0;
};

}  // namespace narrate::language
