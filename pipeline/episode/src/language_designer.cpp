#include "narrate/episode/language_designer.hpp"

#include <string>

#include "narrate/core/error.hpp"
#include "narrate/prompts/prompts.hpp"

namespace narrate::episode {
namespace {

std::string prompt(const char* block, const std::vector<std::string>& arms) {
  return std::string(
      prompts::get(std::string(block) + (arms.size() > 1 ? "_two_arms" : "_one_arm")));
}

// The Task Planner's system prompt; with vision, followed by what its images show.
std::string task_planner_prompt(const std::vector<std::string>& arms, bool vision) {
  std::string p = prompt("task_planner", arms);
  if (vision) p += "\n" + std::string(prompts::get("task_planner_vision"));
  return p;
}

std::vector<Step> steps_of(const language::Plan& plan) {
  std::vector<Step> steps;
  for (const auto& t : plan.tasks) steps.push_back(Step{t, std::nullopt});
  return steps;
}

// A backend failure while formulating is not a crash: the step gets no formulation, which the
// executive turns into Cd (arms held) with this message.
template <class F>
dialect::OdAnswer guarded(F&& f) {
  try {
    return f().answer;
  } catch (const language::LlmError& e) {
    throw InputError(std::string("the language model failed: ") + e.what());
  }
}

}  // namespace

LanguageDesigner::LanguageDesigner(language::LlmBackend& backend, std::vector<std::string> arms,
                                   int max_attempts, CompiledBy by, MotionLimits limits,
                                   bool vision)
    : backend_(backend),
      arms_(std::move(arms)),
      by_(by),
      limits_(limits),
      tp_(backend, task_planner_prompt(arms_, vision), max_attempts),
      od_(backend, prompt("optimization_designer", arms_), max_attempts,
          language::AnswerCheck::Syntax) {}

std::vector<Step> LanguageDesigner::plan(const std::string& instruction, const SceneState& scene,
                                         const std::vector<std::string>& grippers,
                                         std::vector<language::ChatImage> view) {
  return steps_of(tp_.plan(instruction, {&scene, grippers, limits_}, arms_, std::move(view)));
}

std::vector<Step> LanguageDesigner::replan(const std::string& feedback, const SceneState& scene,
                                           const std::vector<std::string>& grippers, int steps_done,
                                           std::vector<language::ChatImage> view) {
  return steps_of(tp_.replan(feedback, {&scene, grippers, limits_}, arms_,
                             static_cast<std::size_t>(steps_done), std::move(view)));
}

Formulated LanguageDesigner::design(const StepContext& ctx) {
  auto answer = guarded([&] {
    return od_.design(ctx.step.task.text, {&ctx.scene, ctx.grippers, limits_});
  });
  return compiled_by(by_, std::move(answer), ctx.scene);
}

Formulated LanguageDesigner::revise(const StepContext& ctx, const std::string& problem) {
  auto answer = guarded([&] { return od_.revise(problem, {&ctx.scene, ctx.grippers, limits_}); });
  return compiled_by(by_, std::move(answer), ctx.scene);
}

Formulated LanguageDesigner::feedback(const StepContext& ctx, const std::string& text) {
  auto answer = guarded([&] { return od_.redesign(text, {&ctx.scene, ctx.grippers, limits_}); });
  return compiled_by(by_, std::move(answer), ctx.scene);
}

std::string LanguageDesigner::describe() const { return backend_.describe(); }

}  // namespace narrate::episode
