#pragma once
// One episode's control loop in one process: the executive decides at every MPC tick, the
// Trajectory Generator solves with the current formulation, and the Trajectory Trackers turn
// its plans into torques at every tick. The DDS participants run the same three blocks in the
// same order at the same ticks, so both compositions give the same motion.

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "narrate/core/scene.hpp"
#include "narrate/episode/executive.hpp"
#include "narrate/mpc/trajectory_generator.hpp"
#include "narrate/tracker/gripper.hpp"
#include "narrate/tracker/trajectory_tracker.hpp"

namespace narrate::episode {

/// One arm as the loop drives it: its model and controller settings.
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

/// The end-effector state the MPC plans from, computed from the joint state with the arm's
/// model. Yaw is unwrapped across calls so the MPC never sees a jump of 2 pi. Every
/// composition observes the arms at the MPC ticks only, so all of them see the same values.
class ArmObserver {
 public:
  explicit ArmObserver(tracker::RobotModel model) : model_(std::move(model)) {}
  /// False (state unchanged) for a joint state of the wrong size or with non-finite values.
  bool observe(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, double gripper_width,
               ArmState& out);

 private:
  tracker::RobotModel model_;
  bool have_ = false;
  double yaw_ = 0.0;
};

/// Tracking figures of an episode.
struct Statistics {
  double tracking_sq = 0.0;  ///< sum of squared tracking errors during motion steps, m^2
  int tracking_samples = 0;
  double tracking_max = 0.0;
  double tracking_rms() const;
  SolveStatistics mpc;
};

/// The closed loop of one episode. Deterministic: no wall clock is read.
class Episode {
 public:
  Episode(std::vector<ArmSetup> arms, mpc::MpcOptions mpc, Progression progression,
          double tick_period = 0.001);
  ~Episode();
  Episode(Episode&&) noexcept;
  Episode& operator=(Episode&&) noexcept;

  /// The plan and who formulates its motions (a plan file: ScriptedDesigner).
  void set_plan(std::vector<Step> steps, std::shared_ptr<Designer> designer);
  /// One control tick at time t: measured arm states in (in the order of the arms), torques
  /// and gripper commands out. `objects` is asked for the scene's objects at MPC ticks.
  std::vector<ArmOutput> tick(double t, const std::vector<ArmInput>& arms,
                              const std::function<std::vector<ObjectState>()>& objects);

  Executive& executive() { return executive_; }
  const Executive& executive() const { return executive_; }
  bool finished() const { return executive_.finished(); }
  bool code_failure() const { return executive_.code_failure(); }
  std::vector<Event> take_events() { return executive_.take_events(); }
  Statistics statistics() const;
  const std::vector<std::string>& arm_names() const { return names_; }
  /// The scene of the last MPC tick (arms as observed, objects).
  const SceneState& scene() const { return scene_; }
  /// Ticks between MPC ticks (dt / tick period).
  int mpc_every() const { return mpc_every_; }

 private:
  struct Arm;
  std::vector<Arm> arms_;
  std::vector<std::string> names_;
  Executive executive_;
  mpc::TrajectoryGenerator tg_;
  int mpc_every_;
  long ticks_ = 0;
  bool moving_ = false;
  std::vector<Vec3> x0_;
  std::optional<mpc::MpcSolution> last_;
  int last_id_ = 0;
  SceneState scene_;
  Statistics stats_;
};

}  // namespace narrate::episode
