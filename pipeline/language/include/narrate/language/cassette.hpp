#pragma once
// Recording and replaying model traffic, so an LLM run can be reproduced exactly. A cassette
// is JSON lines: one {"purpose", "messages", "response"} object per exchange, appended and
// flushed as it happens (nothing is lost if the run dies). Keys are never recorded. A message's
// images are recorded by their digest ("images": [{"mime_type", "bytes", "fnv1a64"}]), not their
// bytes, and replay compares the digests: a request that shows another image is a mismatch.

#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "narrate/language/chat_image.hpp"
#include "narrate/language/llm.hpp"

namespace narrate::language {

/// Passes requests to another backend and appends every exchange to a cassette file.
class RecordingBackend : public LlmBackend {
 public:
  RecordingBackend(std::unique_ptr<LlmBackend> inner, const std::string& path);
  ChatResponse complete(const ChatRequest& request) override;
  std::string describe() const override;

 private:
  std::unique_ptr<LlmBackend> inner_;
  std::string path_;
  std::ofstream out_;
};

/// Answers from a cassette, in order; a request that differs from the recorded one is an
/// LlmError naming the exchange and the first differing message.
class ReplayBackend : public LlmBackend {
 public:
  explicit ReplayBackend(const std::string& path);
  ChatResponse complete(const ChatRequest& request) override;
  std::string describe() const override;
  std::size_t remaining() const { return exchanges_.size() - next_; }

 private:
  struct Exchange {
    ChatRequest request;  ///< the recorded text (its messages carry no image bytes)
    std::vector<std::vector<ImageDigest>> images;  ///< per message, the recorded images
    ChatResponse response;
  };
  std::string path_;
  std::vector<Exchange> exchanges_;
  std::size_t next_ = 0;
};

}  // namespace narrate::language
