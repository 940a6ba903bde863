#include "narrate/language/backends.hpp"

#include "narrate/core/error.hpp"
#include "narrate/language/cassette.hpp"
#include "narrate/language/offline_backend.hpp"

namespace narrate::language {

std::unique_ptr<LlmBackend> make_backend(const BackendOptions& o) {
  std::unique_ptr<LlmBackend> b;
  if (o.kind == "offline") {
    b = std::make_unique<OfflineBackend>();
  } else if (o.kind == "openai") {
    b = std::make_unique<OpenAiBackend>(o.openai);
  } else if (o.kind == "replay") {
    if (o.cassette.empty())
      throw InputError("--llm replay needs --cassette FILE (recorded with --record-llm)");
    try {
      b = std::make_unique<ReplayBackend>(o.cassette);
    } catch (const LlmError& e) {
      throw InputError(e.what());
    }
  } else {
    throw InputError("unknown language backend \"" + o.kind + "\" (offline, openai, replay)");
  }
  if (!o.record.empty()) b = std::make_unique<RecordingBackend>(std::move(b), o.record);
  return b;
}

}  // namespace narrate::language
