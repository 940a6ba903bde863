#pragma once
// The language module as the executive's designer: the Task Planner writes the plan, the
// Optimization Designer each formulation, both over one LLM backend with the embedded prompts
// (one-arm or two-arm), with the paper's retries.

#include <memory>
#include <string>
#include <vector>

#include "narrate/episode/executive.hpp"
#include "narrate/language/designers.hpp"
#include "narrate/language/llm.hpp"

namespace narrate::episode {

/// Task Planner + Optimization Designer over one backend (offline, OpenAI-compatible, replay).
class LanguageDesigner : public Designer {
 public:
  /// `arms`: {""} or {"left", "right"}; `max_attempts`: answers per request the parsers may
  /// reject before the request fails; `by`: who compiles the answers (the Optimization Designer
  /// checks their syntax only, so a compile error takes the executive's retry in every
  /// composition); `limits`: the controller's bounds, told with the scene; `vision`: the Task
  /// Planner's prompt also says that its requests show the front camera's image
  /// (prompts/task_planner_vision.md).
  LanguageDesigner(language::LlmBackend& backend, std::vector<std::string> arms,
                   int max_attempts = 2, CompiledBy by = CompiledBy::Designer,
                   MotionLimits limits = {}, bool vision = false);

  /// The Task Planner's plan for an instruction; `view`: the images its request shows (the
  /// front camera's, with vision; the Optimization Designer is never shown one). Throws
  /// InputError (no usable plan after the retries) or language::LlmError (the backend failed,
  /// or the offline rules do not cover it).
  std::vector<Step> plan(const std::string& instruction, const SceneState& scene,
                         const std::vector<std::string>& grippers,
                         std::vector<language::ChatImage> view = {});
  /// A new plan for what remains after a person's feedback to the Task Planner.
  std::vector<Step> replan(const std::string& feedback, const SceneState& scene,
                           const std::vector<std::string>& grippers, int steps_done,
                           std::vector<language::ChatImage> view = {});

  Formulated design(const StepContext& ctx) override;
  Formulated revise(const StepContext& ctx, const std::string& problem) override;
  Formulated feedback(const StepContext& ctx, const std::string& text) override;
  std::string describe() const override;

  const language::TaskPlanner& task_planner() const { return tp_; }
  const language::OptimizationDesigner& optimization_designer() const { return od_; }

 private:
  language::LlmBackend& backend_;
  std::vector<std::string> arms_;
  CompiledBy by_;
  MotionLimits limits_;
  language::TaskPlanner tp_;
  language::OptimizationDesigner od_;
};

}  // namespace narrate::episode
