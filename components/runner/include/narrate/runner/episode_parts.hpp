#pragma once
// The simulated side of an episode, written once for every composition: the world with its judge
// (the sim participant's, and the one-process run's). Its plan side is episode_plan.hpp.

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
#include "narrate/runner/episode_plan.hpp"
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

}  // namespace narrate::runner
