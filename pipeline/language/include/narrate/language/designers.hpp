#pragma once
// The paper's two language blocks over one LLM backend: the Task Planner (instruction ->
// sub-tasks) and the Optimization Designer (sub-task -> objective and constraints in the
// dialect). Both keep their conversation, so a person's feedback can re-plan or re-formulate.

#include <optional>
#include <string>
#include <vector>

#include "narrate/core/scene.hpp"
#include "narrate/dialect/formulation.hpp"
#include "narrate/language/llm.hpp"
#include "narrate/language/plan.hpp"
#include "narrate/language/scene_description.hpp"

namespace narrate::language {

/// Instruction -> plan. Retries a malformed plan with the error, up to max_attempts.
class TaskPlanner {
 public:
  TaskPlanner(LlmBackend& backend, std::string system_prompt, int max_attempts = 2);
  /// A fresh plan for an instruction (starts a new conversation). `view`: images the request
  /// shows with the scene text (with --vision the front camera's; the system prompt says what
  /// they are). Throws InputError when no attempt gives a usable plan (the episode's Cd
  /// failure) or LlmError when the model fails.
  Plan plan(const std::string& instruction, const SceneFacts& facts,
            const std::vector<std::string>& arms, std::vector<ChatImage> view = {});
  /// Re-plans from the current state after a person's feedback, continuing the conversation
  /// (its earlier messages keep their images); `view` as for plan().
  Plan replan(const std::string& feedback, const SceneFacts& facts,
              const std::vector<std::string>& arms, std::size_t done_tasks,
              std::vector<ChatImage> view = {});
  const std::vector<ChatMessage>& conversation() const { return messages_; }

 private:
  Plan ask(const std::vector<std::string>& arms);
  LlmBackend& backend_;
  std::vector<ChatMessage> messages_;
  int max_attempts_;
};

/// One formulation and how it was obtained.
struct Design {
  dialect::OdAnswer answer;
  /// Compiled against the scene (AnswerCheck::Compile); empty when only the syntax was checked.
  std::optional<dialect::Formulation> formulation;
  int attempts = 1;
  std::vector<std::string> rejected;  ///< the errors of the rejected attempts
};

/// How much the Optimization Designer checks an answer before it takes it.
enum class AnswerCheck {
  Compile,  ///< compiled against the scene: names, shapes, limits
  /// Parsed and its syntax checked only: the answer is compiled once, where the episode compiles
  /// it (episode::CompiledBy), and a compile error comes back through revise().
  Syntax,
};

/// Sub-task -> formulation. Every answer is checked (`check`); a rejected one goes back to the
/// model with the error messages (the paper's retry).
class OptimizationDesigner {
 public:
  OptimizationDesigner(LlmBackend& backend, std::string system_prompt, int max_attempts = 2,
                       AnswerCheck check = AnswerCheck::Compile);
  /// Throws InputError (with every attempt's errors) when no attempt compiles: a Cd failure.
  Design design(const std::string& sub_task, const SceneFacts& facts);
  /// Re-formulates the current sub-task after a person's feedback ("go twice as fast").
  Design redesign(const std::string& feedback, const SceneFacts& facts);
  /// The controller could not use the last formulation (infeasible, `problem` says why).
  Design revise(const std::string& problem, const SceneFacts& facts);
  const std::vector<ChatMessage>& conversation() const { return messages_; }

 private:
  Design ask(const SceneFacts& facts);
  LlmBackend& backend_;
  std::string system_prompt_;
  std::vector<ChatMessage> messages_;
  int max_attempts_;
  AnswerCheck check_;
};

}  // namespace narrate::language
