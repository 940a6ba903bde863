#pragma once
// The three blocks of an episode's control loop as separate stages, each what one participant
// owns when the pipeline runs as DDS participants: the decision stage (arm observers and the
// executive; the language participant), the planning stage (the Trajectory Generator; the MPC
// participant) and the tracking stage (the Trajectory Trackers; the tracker participant).
// Values cross between them, never references, so a transport can sit between any two; the
// in-process Episode calls them in the same order at the same ticks, so every composition
// gives the same motion.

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
  Box hand;  ///< the hand's box in the tool frame, as the planner is told it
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

/// The decision stage: observes the arms and asks the executive at every MPC tick.
class DecisionStage {
 public:
  DecisionStage(const std::vector<ArmSetup>& arms, Progression progression);
  /// The scene from the arms' joint states and the objects, as the executive sees it (the
  /// Task Planner plans from this scene at the start, before the first decision).
  const SceneState& observe(double t, const std::vector<ArmInput>& arms,
                            std::vector<ObjectState> objects);
  /// An MPC tick at time t: the arms' joint states and the objects in, the scene as observed
  /// and the decision out. `last` is the previous tick's solution (null when none was solved),
  /// `solved_with` the formulation id it used.
  const Decision& decide(double t, const std::vector<ArmInput>& arms,
                         std::vector<ObjectState> objects, const mpc::MpcSolution* last,
                         int solved_with);
  /// The scene of the last MPC tick (arms as observed, objects).
  const SceneState& scene() const { return scene_; }
  Executive& executive() { return executive_; }
  const Executive& executive() const { return executive_; }

 private:
  std::vector<ArmObserver> observers_;
  Executive executive_;
  SceneState scene_;
  Decision decision_;
};

/// The planning stage: the Trajectory Generator with the formulation the executive chose.
class PlanningStage {
 public:
  PlanningStage(std::vector<std::string> arms, mpc::MpcOptions options);
  /// An MPC tick: applies the decision's new formulation and solves from `scene` when the
  /// decision asks for a solve. A formulation the designer compiled is taken as it is; one it
  /// left uncompiled is compiled here, against `scene` (over DDS this is the one compiler). One
  /// that does not compile makes every solve with it a hold (status Failed, the compiler's
  /// message), which the executive sends back to the designer. Throws InputError when the
  /// decision does not fit the arms (a participant sent a bad one).
  std::optional<mpc::MpcSolution> plan(const SceneState& scene, const Decision& decision);
  const mpc::MpcOptions& options() const { return tg_.options(); }
  /// The formulation the MPC solves with, as compiled; null before the first and after one
  /// that could not be used (a viewer draws its constraints).
  const dialect::Formulation* formulation() const { return adopted_.get(); }
  /// Per arm: where it was when the current formulation was applied (its x0).
  const std::vector<Vec3>& x0() const { return x0_; }

 private:
  std::string adopt(const FormulationChange& f, const SceneState& scene);  // "" or why not
  std::vector<std::string> arms_;
  mpc::TrajectoryGenerator tg_;
  std::vector<Vec3> x0_;
  std::string rejected_;  // why the current formulation cannot be used ("": it can)
  std::shared_ptr<const dialect::Formulation> adopted_;
};

/// The tracking stage: one Trajectory Tracker per arm, run at every tick.
class TrackingStage {
 public:
  explicit TrackingStage(std::vector<ArmSetup> arms);
  ~TrackingStage();
  TrackingStage(TrackingStage&&) noexcept;
  TrackingStage& operator=(TrackingStage&&) noexcept;

  /// An MPC tick: the decision's holds and gripper commands, and the new plans of `solution`
  /// (when the MPC solved), which start at the arms' observed state in `scene`.
  void apply(double t, const Decision& decision, const SceneState& scene,
             const mpc::MpcSolution* solution, double dt);
  /// Every tick: torques for the measured joint states, and gripper commands that changed.
  /// Allocates nothing: the result lives in the stage and is overwritten by the next call.
  const std::vector<ArmOutput>& update(double t, const std::vector<ArmInput>& arms);
  /// Holds every arm (a participant vanished, the episode was stopped).
  void hold_all(const std::string& reason);
  /// Tracking figures over the motion steps so far (mpc left empty).
  const Statistics& statistics() const { return stats_; }

 private:
  struct Arm;
  std::vector<Arm> arms_;
  std::vector<ArmOutput> outputs_;  // one per arm, torques sized once
  bool moving_ = false;
  Statistics stats_;
};

}  // namespace narrate::episode
