#pragma once
// Finding JSON inside model answers: an LLM may wrap its JSON in prose or a ```json fence.

#include <string_view>
#include <vector>

namespace narrate {

/// Candidate JSON texts in the order an answer usually holds them: the contents of fenced
/// blocks first, then every balanced span opened by `open` ('{' or '['), ignoring brackets
/// inside JSON strings. The views point into `text`.
std::vector<std::string_view> json_candidates(std::string_view text, char open);

}  // namespace narrate
