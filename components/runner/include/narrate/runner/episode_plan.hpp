#pragma once
// The plan side of an episode, written once for every composition: a scripted plan or the Task
// Planner's, the designer of the formulations, and a person's feedback. The language participant
// runs it with no simulator; run_episode() runs it beside the simulated world.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "narrate/core/scene.hpp"
#include "narrate/episode/episode.hpp"
#include "narrate/episode/language_designer.hpp"
#include "narrate/language/llm.hpp"
#include "narrate/runner/in_process.hpp"

namespace narrate::perception {
struct ColorImage;
}  // namespace narrate::perception

namespace narrate::runner {

/// A camera's colour image as the Task Planner is shown it with --vision: a PNG. Throws
/// InputError for an encoding other than rgb8 or bgr8, or too few bytes.
language::ChatImage chat_image_of(const perception::ColorImage& image);

/// The plan side of an episode: a scripted plan or the Task Planner's, the designer of the
/// formulations, and a person's feedback delivered to the Task Planner or the executive.
class EpisodePlan {
 public:
  /// `arms` as the dialect names them; `by`: who compiles the designers' answers (the language
  /// participant leaves them to the MPC participant).
  EpisodePlan(const RunOptions& options, std::vector<std::string> arms,
              episode::CompiledBy by = episode::CompiledBy::Designer);
  /// Makes the plan for the scene at the start (the Task Planner's answer to `query`, or the
  /// plan file's). False when the Task Planner gave no usable plan (a Cd failure: `error()`).
  /// Throws language::LlmError when the backend fails outright.
  bool start(const std::string& query, const SceneState& scene, episode::Executive& executive);
  /// Where the Task Planner's image comes from with RunOptions::vision, called when a request
  /// is made (SimulatedEpisode::front_view in one process). Set it before start().
  void set_view(std::function<language::ChatImage()> view) { view_ = std::move(view); }
  /// Delivers the scripted feedback due at sim time t (and what poll_feedback has) to the
  /// Task Planner (re-plan from `scene`) or the executive (the OD, at its next MPC tick).
  void deliver_due(double t, bool mpc_tick, const SceneState& scene, episode::Executive& executive);
  /// Delivers one message now (a person typed it, or it came over /language/feedback).
  void deliver(double t, const Feedback& f, const SceneState& scene, episode::Executive& executive);
  const std::string& error() const { return error_; }
  std::string designer() const;
  /// The sub-tasks as planned and re-planned.
  const std::vector<std::string>& plan() const { return plan_; }

 private:
  void note(const std::vector<episode::Step>& steps, const std::string& title);
  std::vector<language::ChatImage> view() const;
  const RunOptions& options_;
  std::function<language::ChatImage()> view_;
  std::vector<std::string> arms_;
  episode::CompiledBy by_;
  std::shared_ptr<episode::Designer> designer_;
  std::shared_ptr<episode::LanguageDesigner> language_;
  std::vector<Feedback> feedback_;
  std::size_t next_ = 0;
  std::vector<std::string> plan_;
  std::string error_;
};

/// "t=  3.20 s  " + text: a progress line.
std::string progress_line(double t, const std::string& text);

/// Whether an executive event is the arms holding for a stale estimate (counted in the verdict).
bool is_stale_wait(const episode::Event& e);

}  // namespace narrate::runner
