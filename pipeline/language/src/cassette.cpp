#include "narrate/language/cassette.hpp"

#include <nlohmann/json.hpp>

#include "narrate/core/error.hpp"
#include "narrate/language/chat_image.hpp"

namespace narrate::language {
namespace {

using nlohmann::json;

// An image is recorded by its digest, never its bytes: {"mime_type", "bytes", "fnv1a64"}.
json to_json(const ImageDigest& d) {
  return {{"mime_type", d.mime_type}, {"bytes", d.size}, {"fnv1a64", d.fnv1a64}};
}

ImageDigest image_digest_of(const json& j) {
  return {j.at("mime_type").get<std::string>(), j.at("bytes").get<std::size_t>(),
          j.at("fnv1a64").get<std::string>()};
}

// A message without images is written as before ({"role", "content"}), so cassettes recorded
// without --vision stay as they were.
json to_json(const ChatRequest& r) {
  json m = json::array();
  for (const auto& msg : r.messages) {
    json one = {{"role", msg.role}, {"content", msg.content}};
    for (const auto& image : msg.images) one["images"].push_back(to_json(digest(image)));
    m.push_back(std::move(one));
  }
  return {{"purpose", r.purpose}, {"messages", m}};
}

std::vector<ImageDigest> digests_of(const ChatMessage& m) {
  std::vector<ImageDigest> out;
  for (const auto& image : m.images) out.push_back(digest(image));
  return out;
}

std::string images_text(const std::vector<ImageDigest>& images) {
  if (images.empty()) return "no image";
  std::string out;
  for (const auto& d : images) out += (out.empty() ? "" : "; ") + describe(d);
  return out;
}

}  // namespace

RecordingBackend::RecordingBackend(std::unique_ptr<LlmBackend> inner, const std::string& path)
    : inner_(std::move(inner)), path_(path), out_(path, std::ios::app) {
  if (!out_) throw InputError("cannot write the LLM recording '" + path + "'");
}

std::string RecordingBackend::describe() const {
  return inner_->describe() + " (recorded to " + path_ + ")";
}

ChatResponse RecordingBackend::complete(const ChatRequest& request) {
  const ChatResponse response = inner_->complete(request);
  json line = to_json(request);
  line["backend"] = inner_->describe();
  line["response"] = {{"content", response.content}, {"model", response.model}};
  out_ << line.dump() << "\n";
  out_.flush();  // an interrupted run keeps every exchange so far
  return response;
}

ReplayBackend::ReplayBackend(const std::string& path) : path_(path) {
  const std::string text = read_text_file(path, 256u << 20);
  std::size_t start = 0, lineno = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(start, end - start);
    start = end + 1;
    ++lineno;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    try {
      const json j = json::parse(line);
      Exchange e;
      e.request.purpose = j.at("purpose").get<std::string>();
      for (const auto& m : j.at("messages")) {
        e.request.messages.push_back(
            {m.at("role").get<std::string>(), m.at("content").get<std::string>()});
        std::vector<ImageDigest> images;
        if (m.contains("images"))
          for (const auto& image : m.at("images")) images.push_back(image_digest_of(image));
        e.images.push_back(std::move(images));
      }
      e.response.content = j.at("response").at("content").get<std::string>();
      e.response.model = j.at("response").value("model", "");
      exchanges_.push_back(std::move(e));
    } catch (const json::exception& ex) {
      throw InputError(path + ":" + std::to_string(lineno) +
                       ": not a cassette entry: " + ex.what());
    }
  }
}

std::string ReplayBackend::describe() const { return "replay:" + path_; }

ChatResponse ReplayBackend::complete(const ChatRequest& request) {
  if (next_ >= exchanges_.size())
    throw LlmError(LlmError::Kind::Replay, path_ + ": the cassette has only " +
                                               std::to_string(exchanges_.size()) +
                                               " exchanges; the run asked for more");
  const Exchange& e = exchanges_[next_];
  const std::string where = path_ + ": exchange " + std::to_string(next_ + 1);
  if (e.request.purpose != request.purpose)
    throw LlmError(LlmError::Kind::Replay, where + " was a \"" + e.request.purpose +
                                               "\" request, this one is \"" + request.purpose +
                                               "\"");
  const std::size_t n = std::max(e.request.messages.size(), request.messages.size());
  for (std::size_t i = 0; i < n; ++i) {
    const bool same = i < e.request.messages.size() && i < request.messages.size() &&
                      e.request.messages[i].role == request.messages[i].role &&
                      e.request.messages[i].content == request.messages[i].content;
    if (!same)
      throw LlmError(LlmError::Kind::Replay,
                     where + ": message " + std::to_string(i) +
                         " differs from the recording (the run is not the recorded one)");
    // The same text with another image is another request: the model saw something else.
    if (digests_of(request.messages[i]) != e.images[i])
      throw LlmError(LlmError::Kind::Replay,
                     where + ": message " + std::to_string(i) +
                         " shows other images than the recording (" + images_text(e.images[i]) +
                         " recorded, " + images_text(digests_of(request.messages[i])) + " now)");
  }
  ++next_;
  ChatResponse r = e.response;
  r.latency_s = 0.0;
  return r;
}

}  // namespace narrate::language
