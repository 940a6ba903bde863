#pragma once
// The parts of an episode that are not the control loop, written once for every composition:
// the simulated world with its judge (the sim participant), and the plan with the language
// blocks and a person's feedback (the language participant). run_episode() uses both in one
// process; the DDS participants use one each.

#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "narrate/episode/cell.hpp"
#include "narrate/episode/episode.hpp"
#include "narrate/episode/language_designer.hpp"
#include "narrate/language/llm.hpp"
#include "narrate/runner/in_process.hpp"
#include "narrate/runner/robot_world.hpp"
#include "narrate/sim/checkers.hpp"
#include "narrate/sim/render.hpp"
#include "narrate/sim/scenes.hpp"
#include "narrate/sim/video.hpp"
#include "narrate/sim/world.hpp"

namespace narrate::runner {

/// The simulated robot interface's actuation delay: the command that answers the state of tick k
/// drives the physics step of tick k + 1 (tick 0's drives steps 0 and 1). A robot behind a
/// network behaves so; here it lets the exchange with a tracker in another process overlap the
/// physics step instead of adding to it. Every composition steps by this rule, so they agree.
constexpr unsigned long long command_tick_of_step(unsigned long long k) {
  return k == 0 ? 0 : k - 1;
}

/// The simulated cell as its robot side describes it: each arm's URDF text (the file the
/// simulator loads), base pose, tool link, controlled joints with their URDF limits, home
/// posture, gripper and hand box; the physics tick as the control period. The simulator
/// participant publishes it; every participant builds its arms from it.
episode::CellDescription cell_description(const sim::SceneSpec& scene);

/// The arms of a task scene as the loop drives them: episode::arm_setups(cell_description()).
std::vector<episode::ArmSetup> episode_arms(const sim::SceneSpec& scene);

/// The simulator side of an episode: world, judge, end-effector path, video, real-time pacing.
class SimulatedEpisode final : public RobotWorld {
 public:
  /// Throws InputError for a bad task name or a query the judge cannot read.
  explicit SimulatedEpisode(const RunOptions& options);
  ~SimulatedEpisode() override;

  const sim::SceneSpec& scene() const { return scene_; }
  const std::string& query() const { return query_; }
  double time() const override { return world_.time(); }
  /// The physics tick, s.
  double tick_period() const { return world_.time_step(); }
  /// The episode's end in sim time (the task's limit or --time-limit).
  double limit() const { return limit_; }
  /// Measured joint states and gripper widths, in the order of episode_arms().
  std::vector<episode::ArmInput> inputs() const override;
  std::vector<ObjectState> objects() const override;
  /// The front camera's view now, as the simulated camera gives it (rendered, with the sensor
  /// model's noise for the run's seed and this physics step) encoded as a PNG.
  language::ChatImage front_view() const;
  /// Torques and gripper commands for the next step.
  void apply(const std::vector<episode::ArmOutput>& out) override;
  /// Starts the episode's wall clock (real-time factor, `--real-time` pacing) now: just before
  /// tick 0, so setting up — building the world, waiting for DDS peers — is not counted.
  void start_clock() override { wall0_ = std::chrono::steady_clock::now(); }
  /// Holds every arm in the simulator (no controller runs).
  void hold_arms() override;
  /// One physics step; the judge, the path length, the video and the pacing follow it.
  void step() override;
  /// The plan is done (or failed): the episode ends after the settle time.
  void mark_finished() override;
  /// True when the episode is over: time limit, or settled after the plan.
  bool over() const override;
  /// The verdict and the simulator's figures; the caller adds the plan's and the loop's.
  RunResult result(bool code_failure, bool plan_finished) const override;

 private:
  RunOptions options_;
  sim::SceneSpec scene_;
  std::string query_;
  sim::World world_;
  sim::EpisodeMonitor monitor_;
  std::vector<std::string> robots_;
  double limit_;
  double finished_at_ = -1.0;
  std::vector<double> ee_distance_;  // per arm, in the order of the snapshot's grippers
  std::vector<std::string> ee_arm_;  // ... and their robots
  std::vector<Vec3> last_tcp_;
  std::unique_ptr<sim::VideoWriter> video_;
  sim::Renderer renderer_;
  const sim::Camera* viewer_ = nullptr;
  int frame_ = 0;
  std::chrono::steady_clock::time_point wall0_;
};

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
