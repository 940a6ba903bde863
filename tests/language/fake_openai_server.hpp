#pragma once
// A local OpenAI-compatible Chat Completions server on loopback (a real socket), serving
// scripted answers: canned text, slow answers, 429/500/401/404, malformed JSON. Tests point the
// real client at it.

#include <httplib.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

namespace narrate::testing {

/// One scripted reply.
struct Reply {
  Reply() = default;
  Reply(int status_code, std::string raw_body, std::string text = "", std::string retry = "")
      : status(status_code),
        body(std::move(raw_body)),
        content(std::move(text)),
        retry_after(std::move(retry)) {}
  int status = 200;
  std::string body;  ///< raw body; empty = a chat completion carrying `content`
  std::string content;
  std::string retry_after;  ///< Retry-After header, if any
  /// Held back until the server is destroyed: an answer that comes later than any client
  /// timeout, whatever the machine's load (no sleep to outlast).
  bool held = false;
};

/// What the server saw.
struct Received {
  std::string authorization;
  nlohmann::json body;
};

class FakeOpenAiServer {
 public:
  FakeOpenAiServer() {
    server_.Post(
        "/v1/chat/completions", [this](const httplib::Request& req, httplib::Response& res) {
          Reply r;
          {
            std::unique_lock lock(mutex_);
            Received rec;
            rec.authorization = req.get_header_value("Authorization");
            try {
              rec.body = nlohmann::json::parse(req.body);
            } catch (...) {
            }
            received_.push_back(rec);
            if (!replies_.empty()) {
              r = replies_.front();
              if (replies_.size() > 1 || !repeat_last_) replies_.pop_front();
            } else {
              r.content = "no reply scripted";
            }
            released_.wait(lock, [&] { return !r.held || closing_; });
          }
          res.status = r.status;
          if (!r.retry_after.empty()) res.set_header("Retry-After", r.retry_after);
          std::string body = r.body;
          if (body.empty() && r.status == 200) {
            nlohmann::json j = {{"id", "chatcmpl-test"},
                                {"object", "chat.completion"},
                                {"model", "fake-model"},
                                {"choices",
                                 {{{"index", 0},
                                   {"message", {{"role", "assistant"}, {"content", r.content}}},
                                   {"finish_reason", "stop"}}}}};
            body = j.dump();
          }
          res.set_content(body, "application/json");
        });
    port_ = server_.bind_to_any_port("127.0.0.1");
    thread_ = std::thread([this] { server_.listen_after_bind(); });
    while (!server_.is_running()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ~FakeOpenAiServer() {
    {
      std::lock_guard lock(mutex_);
      closing_ = true;  // held replies go out, so the server's workers can end
    }
    released_.notify_all();
    server_.stop();
    thread_.join();
  }

  std::string base_url() const { return "http://127.0.0.1:" + std::to_string(port_) + "/v1"; }
  void script(std::vector<Reply> replies, bool repeat_last = false) {
    std::lock_guard lock(mutex_);
    replies_.assign(replies.begin(), replies.end());
    repeat_last_ = repeat_last;
  }
  std::vector<Received> received() {
    std::lock_guard lock(mutex_);
    return received_;
  }

 private:
  httplib::Server server_;
  int port_ = 0;
  std::thread thread_;
  std::mutex mutex_;
  std::condition_variable released_;
  bool closing_ = false;
  std::deque<Reply> replies_;
  bool repeat_last_ = false;
  std::vector<Received> received_;
};

}  // namespace narrate::testing
