#pragma once
// A local OpenAI-compatible Chat Completions server on loopback (a real socket), serving
// scripted answers: canned text, slow answers, 429/500/401/404, malformed JSON. Tests point the
// real client at it.

#include <httplib.h>

#include <atomic>
#include <chrono>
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
  Reply(int status_code, std::string raw_body, std::string text = "", double delay = 0.0,
        std::string retry = "")
      : status(status_code),
        body(std::move(raw_body)),
        content(std::move(text)),
        delay_s(delay),
        retry_after(std::move(retry)) {}
  int status = 200;
  std::string body;  ///< raw body; empty = a chat completion carrying `content`
  std::string content;
  double delay_s = 0.0;
  std::string retry_after;  ///< Retry-After header, if any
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
            std::lock_guard lock(mutex_);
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
          }
          if (r.delay_s > 0.0)
            std::this_thread::sleep_for(std::chrono::duration<double>(r.delay_s));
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
  std::deque<Reply> replies_;
  bool repeat_last_ = false;
  std::vector<Received> received_;
};

}  // namespace narrate::testing
