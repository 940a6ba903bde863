#include "narrate/runner/episode_plan.hpp"

#include <algorithm>
#include <cstdio>

#include "narrate/core/error.hpp"
#include "narrate/perception/camera_frame.hpp"

namespace narrate::runner {

language::ChatImage chat_image_of(const perception::ColorImage& image) {
  return {"image/png", perception::encode_png(image, "vision: the front camera's image")};
}

std::string progress_line(double t, const std::string& text) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "t=%6.2f s  ", t);
  return buf + text;
}

bool is_stale_wait(const episode::Event& e) {
  return e.kind == episode::Event::Kind::Waiting && e.text.rfind("holding", 0) == 0;
}

EpisodePlan::EpisodePlan(const RunOptions& options, std::vector<std::string> arms,
                         episode::CompiledBy by)
    : options_(options),
      arms_(std::move(arms)),
      by_(by),
      designer_(options.designer),
      feedback_(options.feedback) {
  std::stable_sort(feedback_.begin(), feedback_.end(),
                   [](const Feedback& a, const Feedback& b) { return a.at_s < b.at_s; });
}

std::string EpisodePlan::designer() const {
  return designer_ ? designer_->describe() : "plan file";
}

void EpisodePlan::note(const std::vector<episode::Step>& steps, const std::string& title) {
  if (options_.progress) options_.progress(title);
  for (std::size_t i = 0; i < steps.size(); ++i) {
    plan_.push_back(language::describe(steps[i].task));
    if (options_.progress)
      options_.progress("  " + std::to_string(i + 1) + ". " + steps[i].task.text);
  }
}

std::vector<language::ChatImage> EpisodePlan::view() const {
  if (!options_.vision) return {};
  return {view_()};
}

bool EpisodePlan::start(const std::string& query, const SceneState& scene,
                        episode::Executive& executive) {
  std::vector<episode::Step> steps = options_.plan;
  if (steps.empty() && options_.llm) {
    if (options_.vision && !view_)
      throw InputError(
          "vision: this composition has no camera image for the Task Planner (run it in one "
          "process: narrate run --vision)");
    // The language blocks are told the MPC's bounds, so no rule copies them.
    language_ = std::make_shared<episode::LanguageDesigner>(
        *options_.llm, arms_, options_.design_attempts, by_,
        MotionLimits{options_.mpc.max_speed, options_.mpc.max_yaw_rate}, options_.vision);
    designer_ = language_;
    try {
      steps = language_->plan(query, scene, std::vector<std::string>(scene.arms.size(), "open"),
                              view());
      note(steps, "plan (" + designer_->describe() + ") for \"" + query + "\":");
    } catch (const InputError& e) {
      // The Task Planner gave no usable plan: Cd, the arms hold.
      error_ = std::string("code failure (no usable plan): ") + e.what();
      if (options_.progress) options_.progress(std::string("no usable plan: ") + e.what());
      return false;
    }
  } else if (!steps.empty()) {
    note(steps, "plan (plan file):");
  }
  if (!designer_) designer_ = std::make_shared<episode::ScriptedDesigner>(by_);
  if (steps.empty()) throw InputError("run: no plan and no language backend");
  executive.set_plan(std::move(steps), designer_);
  return true;
}

void EpisodePlan::deliver(double t, const Feedback& f, const SceneState& scene,
                          episode::Executive& executive) {
  if (options_.progress)
    options_.progress(progress_line(
        t, std::string("feedback to the ") +
               (f.to_task_planner ? "Task Planner" : "Optimization Designer") + ": " + f.text));
  if (!language_) {
    if (options_.progress) options_.progress("  ignored: a scripted plan takes no feedback");
    return;
  }
  if (!f.to_task_planner) {
    executive.feedback(f.text);
    return;
  }
  try {
    auto steps = language_->replan(f.text, scene, executive.gripper_facts(scene),
                                   executive.steps_done(), view());
    note(steps, "new plan:");
    executive.replace_remaining(std::move(steps));
  } catch (const std::exception& e) {
    if (options_.progress) options_.progress(std::string("  the plan stays: ") + e.what());
  }
}

void EpisodePlan::deliver_due(double t, bool mpc_tick, const SceneState& scene,
                              episode::Executive& executive) {
  while (next_ < feedback_.size() && feedback_[next_].at_s <= t + 1e-9)
    deliver(t, feedback_[next_++], scene, executive);
  if (options_.poll_feedback && mpc_tick)
    if (const auto f = options_.poll_feedback()) deliver(t, *f, scene, executive);
}

}  // namespace narrate::runner
