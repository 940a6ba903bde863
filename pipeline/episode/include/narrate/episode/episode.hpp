#pragma once
// The episode executive: runs a plan's steps through the Trajectory Generator (every MPC period)
// and the Trajectory Trackers (every tick), with the paper's sub-task progression (eq. 8):
// the next sub-task starts when J <= eps1, when dJ stays below eps2, or after t_max.

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "narrate/core/scene.hpp"
#include "narrate/episode/step.hpp"
#include "narrate/mpc/trajectory_generator.hpp"
#include "narrate/tracker/gripper.hpp"
#include "narrate/tracker/trajectory_tracker.hpp"

namespace narrate::episode {

/// When a sub-task ends (thresholds of eq. 8, plus what makes them robust in closed loop).
struct Progression {
  double objective_epsilon = 2e-4;  ///< eps1 on J (the MPC cost over the horizon)
  double delta_epsilon = 1e-5;      ///< eps2 on |dJ| ...
  int delta_steps = 4;              ///< ... for this many consecutive MPC steps
  double min_time = 0.3;            ///< s before dJ may end a sub-task (the arm must get going)
  double max_time = 8.0;            ///< t_max, s
  double gripper_min_time = 0.15;   ///< s a gripper action lasts at least
  double gripper_max_time = 1.2;    ///< s at most, settled or not
};

/// One arm as the executive drives it: its model and controller settings.
struct ArmSetup {
  std::string name;  ///< "" single arm, "left", "right"
  tracker::RobotModel model;
  tracker::TrackerConfig tracker;
  tracker::GripperConfig gripper;
};

/// Measured state of one arm at a tick.
struct ArmInput {
  Eigen::VectorXd q, qd;
  double gripper_width = 0.08;
};

/// Commands for one arm at a tick.
struct ArmOutput {
  Eigen::VectorXd torque;
  std::optional<tracker::GripperCommand> gripper;  ///< only when it changes
};

/// Something the episode reports (progress, failures).
struct Event {
  enum class Kind { StepStarted, StepEnded, CodeFailure, SolveHold, Finished };
  Kind kind;
  double t;
  int step;  ///< 0-based
  std::string text;
};

/// Running figures of an episode.
struct Statistics {
  int solves = 0;
  int holds = 0;
  std::vector<double> solve_times;
  double ee_distance = 0.0;  ///< end-effector path length, summed over arms, m
  double tracking_sq = 0.0;  ///< sum of squared tracking errors during motion steps
  int tracking_samples = 0;
  double tracking_max = 0.0;
  double tracking_rms() const;
};

/// Designs the formulation of a motion step at its start (a scripted answer, or the Optimization
/// Designer asked with the scene). Throws InputError when it cannot: the episode's Cd failure.
using Designer =
    std::function<dialect::OdAnswer(const Step& step, int index, const SceneState& scene)>;

/// The closed loop of one episode. Deterministic: no wall clock is read.
class Episode {
 public:
  Episode(std::vector<ArmSetup> arms, mpc::MpcOptions mpc, Progression progression,
          double tick_period = 0.001);
  ~Episode();
  Episode(Episode&&) noexcept;
  Episode& operator=(Episode&&) noexcept;

  /// The steps to execute from now on (a new plan after feedback replaces the rest).
  void set_plan(std::vector<Step> steps, Designer designer);
  /// One control tick at time t: measured arm states in (in the order of the arms), torques
  /// and gripper commands out. `objects` is asked for the scene's objects when an MPC solve is due.
  std::vector<ArmOutput> tick(double t, const std::vector<ArmInput>& arms,
                              const std::function<std::vector<ObjectState>()>& objects);

  bool finished() const { return finished_; }
  bool code_failure() const { return code_failure_; }
  int current_step() const { return step_; }
  int step_count() const { return static_cast<int>(steps_.size()); }
  const std::vector<Step>& steps() const { return steps_; }
  /// Events since the last call.
  std::vector<Event> take_events();
  const Statistics& statistics() const { return stats_; }
  const std::vector<std::string>& arm_names() const { return names_; }
  /// The end-effector state of every arm at the last tick (what the MPC plans from).
  const SceneState& arm_scene() const { return scene_; }

 private:
  struct Arm;
  void begin_step(double t, const std::function<std::vector<ObjectState>()>& objects);
  void end_step(double t, const std::string& why);
  void solve(double t, const std::function<std::vector<ObjectState>()>& objects);

  std::vector<Arm> arms_;
  std::vector<std::string> names_;
  mpc::TrajectoryGenerator tg_;
  Progression progression_;
  double tick_;
  int mpc_every_;
  std::vector<Step> steps_;
  Designer designer_;
  int step_ = 0;
  bool started_ = false;
  bool finished_ = false;
  bool code_failure_ = false;
  double step_t0_ = 0.0;
  int ticks_in_step_ = 0;
  int small_delta_ = 0;
  SceneState scene_;
  std::vector<Event> events_;
  Statistics stats_;
};

}  // namespace narrate::episode
