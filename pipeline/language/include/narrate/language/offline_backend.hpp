#pragma once
// The offline backend: a deterministic rule-based planner behind the LLM interface. It is not
// an LLM. It reads the same requests the Task Planner and the Optimization Designer send to a
// model and answers them with the plans and formulations an LLM would write, for the paper's
// six task families and their variations; anything else gets an error that says what it
// understands and how to use an LLM instead.

#include <string>

#include "narrate/language/llm.hpp"

namespace narrate::language {

/// Rule-based answers for the Task Planner ("tp") and the Optimization Designer ("od").
class OfflineBackend : public LlmBackend {
 public:
  /// Throws LlmError (kind NotUnderstood) for an instruction or sub-task outside its rules.
  ChatResponse complete(const ChatRequest& request) override;
  std::string describe() const override { return "offline"; }
  /// What it understands, in a sentence or two (for errors and --help).
  static std::string understood();
};

}  // namespace narrate::language
