#include "narrate/language/designers.hpp"

#include <spdlog/spdlog.h>

#include <cstdio>

#include "narrate/core/error.hpp"

namespace narrate::language {
namespace {

// The paper's retry: ask, check the answer with `parse`; a rejected answer goes back to the
// model with the error, up to `max_attempts` answers. `errors` collects every rejection.
template <class Parse>
auto ask_until_valid(LlmBackend& backend, std::vector<ChatMessage>& messages, const char* purpose,
                     int max_attempts, const char* block, const char* usable, const char* form,
                     std::vector<std::string>& errors, Parse parse) {
  for (int attempt = 1;; ++attempt) {
    ChatRequest req;
    req.purpose = purpose;
    req.messages = messages;
    const ChatResponse r = backend.complete(req);
    messages.push_back({"assistant", r.content});
    try {
      return parse(r.content, attempt);
    } catch (const InputError& e) {
      errors.push_back(e.what());
      spdlog::warn("{} answer rejected (attempt {}/{}): {}", block, attempt, max_attempts,
                   e.what());
      if (attempt >= max_attempts) {
        std::string all;
        for (const auto& m : errors) all += (all.empty() ? "" : " | ") + m;
        throw InputError(std::string("the ") + block + " gave no usable " + usable + " in " +
                         std::to_string(attempt) + " attempts: " + all);
      }
      messages.push_back({"user", "Your answer was rejected:\n" + std::string(e.what()) +
                                      "\nAnswer again with only the corrected " + form + "."});
    }
  }
}

}  // namespace

TaskPlanner::TaskPlanner(LlmBackend& backend, std::string system_prompt, int max_attempts)
    : backend_(backend), max_attempts_(std::max(1, max_attempts)) {
  messages_.push_back({"system", std::move(system_prompt)});
}

Plan TaskPlanner::ask(const std::vector<std::string>& arms) {
  std::vector<std::string> errors;
  return ask_until_valid(backend_, messages_, "tp", max_attempts_, "Task Planner", "plan",
                         "JSON list", errors,
                         [&](const std::string& text, int) { return parse_plan(text, arms); });
}

Plan TaskPlanner::plan(const std::string& instruction, const SceneFacts& facts,
                       const std::vector<std::string>& arms, std::vector<ChatImage> view) {
  messages_.resize(1);  // keep the system prompt only
  messages_.push_back(
      {"user", describe_scene(facts) + "Instruction: " + instruction, std::move(view)});
  return ask(arms);
}

Plan TaskPlanner::replan(const std::string& feedback, const SceneFacts& facts,
                         const std::vector<std::string>& arms, std::size_t done_tasks,
                         std::vector<ChatImage> view) {
  messages_.push_back({"user",
                       describe_scene(facts) + "Sub-tasks done so far: " +
                           std::to_string(done_tasks) + ".\nFeedback: " + feedback +
                           "\nWrite the plan for what remains, from the current state.",
                       std::move(view)});
  return ask(arms);
}

OptimizationDesigner::OptimizationDesigner(LlmBackend& backend, std::string system_prompt,
                                           int max_attempts, AnswerCheck check)
    : backend_(backend),
      system_prompt_(std::move(system_prompt)),
      max_attempts_(std::max(1, max_attempts)),
      check_(check) {}

Design OptimizationDesigner::ask(const SceneFacts& facts) {
  Design d;
  return ask_until_valid(
      backend_, messages_, "od", max_attempts_, "Optimization Designer", "formulation",
      "JSON object", d.rejected, [&](const std::string& text, int attempt) {
        d.answer = dialect::parse_od_answer(text);
        if (check_ == AnswerCheck::Compile)
          d.formulation =
              dialect::compile(d.answer, dialect::Environment::from_scene(*facts.scene));
        else
          dialect::check_syntax(d.answer);
        d.attempts = attempt;
        return d;
      });
}

Design OptimizationDesigner::design(const std::string& sub_task, const SceneFacts& facts) {
  if (!facts.scene) throw std::invalid_argument("OptimizationDesigner::design: no scene");
  messages_.clear();
  messages_.push_back({"system", system_prompt_});
  messages_.push_back({"user", describe_scene(facts) + "Sub-task: " + sub_task});
  return ask(facts);
}

Design OptimizationDesigner::redesign(const std::string& feedback, const SceneFacts& facts) {
  if (!facts.scene) throw std::invalid_argument("OptimizationDesigner::redesign: no scene");
  if (messages_.size() < 2) throw std::logic_error("OptimizationDesigner::redesign before design");
  messages_.push_back({"user", describe_scene(facts) + "Feedback: " + feedback +
                                   "\nWrite the formulation for the same sub-task again, taking "
                                   "the feedback into account."});
  return ask(facts);
}

Design OptimizationDesigner::revise(const std::string& problem, const SceneFacts& facts) {
  if (!facts.scene) throw std::invalid_argument("OptimizationDesigner::revise: no scene");
  if (messages_.size() < 2) throw std::logic_error("OptimizationDesigner::revise before design");
  messages_.push_back({"user", describe_scene(facts) +
                                   "The controller could not use this formulation: " + problem +
                                   "\nWrite the formulation for the same sub-task again."});
  return ask(facts);
}

}  // namespace narrate::language
