#pragma once
// Any OpenAI-compatible Chat Completions endpoint (OpenAI, Ollama, vLLM, llama.cpp server).

#include <string>

#include "narrate/language/llm.hpp"

namespace narrate::language {

/// Where and how to reach the server.
struct OpenAiConfig {
  std::string base_url = "https://api.openai.com/v1";  ///< ".../v1"; /chat/completions is added
  std::string model = "gpt-4o";
  /// Environment variable holding the key; its value is never logged, printed or recorded.
  /// An unset or empty variable sends no Authorization header (local servers need none).
  std::string api_key_env = "OPENAI_API_KEY";
  double connect_timeout_s = 10.0;
  double timeout_s = 120.0;  ///< whole request
  int max_attempts = 5;      ///< retries on 429, 5xx and timeouts
  double backoff_initial_s = 0.5;
  double backoff_max_s = 16.0;
};

/// Chat Completions over HTTP(S) with libcurl; retries with exponential backoff (honouring
/// Retry-After), clear errors for 401, an unknown model and a refused connection.
class OpenAiBackend : public LlmBackend {
 public:
  explicit OpenAiBackend(OpenAiConfig config);
  ChatResponse complete(const ChatRequest& request) override;
  std::string describe() const override;
  const OpenAiConfig& config() const { return config_; }

 private:
  OpenAiConfig config_;
};

}  // namespace narrate::language
