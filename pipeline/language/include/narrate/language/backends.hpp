#pragma once
// Choosing a backend by name, as the command line does (--llm offline|openai|replay).

#include <memory>
#include <string>

#include "narrate/language/llm.hpp"
#include "narrate/language/openai_backend.hpp"

namespace narrate::language {

/// Which backend and how to reach it.
struct BackendOptions {
  std::string kind = "offline";  ///< offline, openai, replay
  OpenAiConfig openai;           ///< for openai
  std::string cassette;          ///< for replay: the recorded file
  std::string record;            ///< any kind: also record every exchange to this file
};

/// The backend; throws InputError for an unknown kind, a replay without a cassette or a
/// cassette that cannot be read.
std::unique_ptr<LlmBackend> make_backend(const BackendOptions& options);

}  // namespace narrate::language
