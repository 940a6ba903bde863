#include "narrate/language/openai_backend.hpp"

#include <curl/curl.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "narrate/language/chat_image.hpp"

namespace narrate::language {
namespace {

using nlohmann::json;

void global_init() {
  // libcurl requires one process-wide initialisation before any handle is made.
  static std::once_flag once;
  std::call_once(once, [] { curl_global_init(CURL_GLOBAL_DEFAULT); });
}

struct CurlDeleter {
  void operator()(CURL* c) const { curl_easy_cleanup(c); }
};
struct SlistDeleter {
  void operator()(curl_slist* s) const { curl_slist_free_all(s); }
};

std::size_t write_body(char* data, std::size_t size, std::size_t n, void* user) {
  auto* body = static_cast<std::string*>(user);
  if (body->size() > (8u << 20)) return 0;  // refuse absurd answers
  body->append(data, size * n);
  return size * n;
}

std::size_t write_header(char* data, std::size_t size, std::size_t n, void* user) {
  const std::string line(data, size * n);
  auto* retry_after = static_cast<double*>(user);
  static const std::string key = "retry-after:";
  if (line.size() > key.size()) {
    std::string lower = line.substr(0, key.size());
    for (auto& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (lower == key) {
      char* end = nullptr;
      const double v = std::strtod(line.c_str() + key.size(), &end);
      if (end != line.c_str() + key.size() && std::isfinite(v) && v >= 0.0) *retry_after = v;
    }
  }
  return size * n;
}

std::string server_message(const std::string& body) {
  try {
    const json j = json::parse(body);
    if (j.contains("error")) {
      const json& e = j["error"];
      if (e.is_string()) return e.get<std::string>();
      if (e.is_object() && e.contains("message") && e["message"].is_string())
        return e["message"].get<std::string>();
    }
  } catch (const json::exception&) {
  }
  return body.substr(0, 300);
}

// A message as Chat Completions takes it: plain text as a string; text with images as the
// content-part array, the text first, each image a base64 data URL the server decodes.
json message_json(const ChatMessage& m) {
  if (m.images.empty()) return {{"role", m.role}, {"content", m.content}};
  json parts = json::array({{{"type", "text"}, {"text", m.content}}});
  for (const auto& image : m.images)
    parts.push_back(
        {{"type", "image_url"}, {"image_url", {{"url", data_url(image)}, {"detail", "auto"}}}});
  return {{"role", m.role}, {"content", std::move(parts)}};
}

}  // namespace

OpenAiBackend::OpenAiBackend(OpenAiConfig config) : config_(std::move(config)) {
  while (!config_.base_url.empty() && config_.base_url.back() == '/') config_.base_url.pop_back();
  if (config_.base_url.rfind("http://", 0) != 0 && config_.base_url.rfind("https://", 0) != 0)
    throw LlmError(LlmError::Kind::Other, "base URL must start with http:// or https://, found \"" +
                                              config_.base_url + "\"");
  if (config_.model.empty()) throw LlmError(LlmError::Kind::Other, "no model name given");
  if (config_.max_attempts < 1) config_.max_attempts = 1;
  global_init();
}

std::string OpenAiBackend::describe() const {
  return "openai:" + config_.model + "@" + config_.base_url;
}

ChatResponse OpenAiBackend::complete(const ChatRequest& request) {
  json body;
  body["model"] = config_.model;
  body["temperature"] = request.temperature;
  body["max_tokens"] = request.max_tokens;
  body["messages"] = json::array();
  for (const auto& m : request.messages) body["messages"].push_back(message_json(m));
  const std::string payload = body.dump();
  const std::string url = config_.base_url + "/chat/completions";
  const char* key =
      config_.api_key_env.empty() ? nullptr : std::getenv(config_.api_key_env.c_str());

  const auto start = std::chrono::steady_clock::now();
  double delay = config_.backoff_initial_s;
  for (int attempt = 1;; ++attempt) {
    std::unique_ptr<CURL, CurlDeleter> curl(curl_easy_init());
    if (!curl) throw LlmError(LlmError::Kind::Other, "libcurl could not create a handle");
    curl_slist* raw = curl_slist_append(nullptr, "Content-Type: application/json");
    // No "Expect: 100-continue" (libcurl adds it to bodies over 1 MB, as one with an image can
    // be): a server that does not answer it would cost a second per request.
    raw = curl_slist_append(raw, "Expect:");
    if (key && *key)
      raw = curl_slist_append(raw, ("Authorization: Bearer " + std::string(key)).c_str());
    std::unique_ptr<curl_slist, SlistDeleter> headers(raw);
    std::string response;
    double retry_after = -1.0;
    curl_easy_setopt(curl.get(), CURLOPT_URL, url.c_str());
    curl_easy_setopt(curl.get(), CURLOPT_HTTPHEADER, headers.get());
    curl_easy_setopt(curl.get(), CURLOPT_POSTFIELDS, payload.c_str());
    curl_easy_setopt(curl.get(), CURLOPT_POSTFIELDSIZE, static_cast<long>(payload.size()));
    curl_easy_setopt(curl.get(), CURLOPT_WRITEFUNCTION, &write_body);
    curl_easy_setopt(curl.get(), CURLOPT_WRITEDATA, &response);
    curl_easy_setopt(curl.get(), CURLOPT_HEADERFUNCTION, &write_header);
    curl_easy_setopt(curl.get(), CURLOPT_HEADERDATA, &retry_after);
    curl_easy_setopt(curl.get(), CURLOPT_CONNECTTIMEOUT_MS,
                     static_cast<long>(config_.connect_timeout_s * 1e3));
    curl_easy_setopt(curl.get(), CURLOPT_TIMEOUT_MS, static_cast<long>(config_.timeout_s * 1e3));
    curl_easy_setopt(curl.get(), CURLOPT_NOSIGNAL, 1L);
    const CURLcode rc = curl_easy_perform(curl.get());
    long status = 0;
    curl_easy_getinfo(curl.get(), CURLINFO_RESPONSE_CODE, &status);

    bool retry = false;
    LlmError error(LlmError::Kind::Other, "");
    if (rc == CURLE_OPERATION_TIMEDOUT) {
      error = LlmError(LlmError::Kind::Timeout, "no answer from " + url + " within " +
                                                    std::to_string(config_.timeout_s) + " s");
      retry = true;
    } else if (rc == CURLE_COULDNT_CONNECT) {
      throw LlmError(LlmError::Kind::Connection,
                     "cannot connect to " + url + ": connection refused (is the server running?)");
    } else if (rc == CURLE_COULDNT_RESOLVE_HOST) {
      throw LlmError(LlmError::Kind::Connection, "cannot resolve the host of " + url);
    } else if (rc != CURLE_OK) {
      throw LlmError(LlmError::Kind::Connection,
                     "request to " + url + " failed: " + curl_easy_strerror(rc));
    } else if (status == 401 || status == 403) {
      throw LlmError(LlmError::Kind::Unauthorized, "the server refused the API key (HTTP " +
                                                       std::to_string(status) + "): set $" +
                                                       config_.api_key_env + " to a valid key (" +
                                                       server_message(response) + ")");
    } else if (status == 404) {
      const std::string msg = server_message(response);
      if (msg.find("model") != std::string::npos)
        throw LlmError(
            LlmError::Kind::UnknownModel,
            "model \"" + config_.model + "\" is not available at " + config_.base_url + ": " + msg);
      throw LlmError(LlmError::Kind::Other,
                     "HTTP 404 at " + url + ": check the base URL (it usually ends in /v1)");
    } else if (status == 429) {
      error = LlmError(LlmError::Kind::RateLimited, "rate limited by " + config_.base_url +
                                                        " (HTTP 429): " + server_message(response));
      retry = true;
    } else if (status >= 500) {
      error = LlmError(LlmError::Kind::Server, "server error HTTP " + std::to_string(status) +
                                                   " from " + config_.base_url + ": " +
                                                   server_message(response));
      retry = true;
    } else if (status != 200) {
      throw LlmError(LlmError::Kind::Other, "HTTP " + std::to_string(status) + " from " + url +
                                                ": " + server_message(response));
    } else {
      try {
        const json j = json::parse(response);
        const json& content = j.at("choices").at(0).at("message").at("content");
        if (!content.is_string())
          throw json::type_error::create(302, "content is not a string", nullptr);
        ChatResponse out;
        out.content = content.get<std::string>();
        out.model = j.contains("model") && j["model"].is_string() ? j["model"].get<std::string>()
                                                                  : config_.model;
        out.latency_s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        out.attempts = attempt;
        return out;
      } catch (const json::exception&) {
        throw LlmError(LlmError::Kind::BadResponse, "the answer from " + url +
                                                        " is not a Chat Completions response (no "
                                                        "choices[0].message.content): " +
                                                        response.substr(0, 200));
      }
    }
    if (!retry || attempt >= config_.max_attempts) {
      if (attempt > 1)
        throw LlmError(error.kind(), std::string(error.what()) + " (after " +
                                         std::to_string(attempt) + " attempts)");
      throw error;
    }
    const double wait = retry_after >= 0.0 ? std::min(retry_after, config_.backoff_max_s) : delay;
    spdlog::warn("{} (attempt {}/{}), retrying in {:.2f} s", error.what(), attempt,
                 config_.max_attempts, wait);
    std::this_thread::sleep_for(std::chrono::duration<double>(wait));
    delay = std::min(delay * 2.0, config_.backoff_max_s);
  }
}

}  // namespace narrate::language
