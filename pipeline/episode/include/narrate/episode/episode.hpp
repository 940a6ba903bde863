#pragma once
// One episode's control loop in one process: the decision stage (executive) at every MPC tick,
// the planning stage (Trajectory Generator) with the current formulation, and the tracking
// stage (Trajectory Trackers) at every tick. The DDS participants run the same three stages in
// the same order at the same ticks, so both compositions give the same motion.

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "narrate/core/scene.hpp"
#include "narrate/episode/stages.hpp"

namespace narrate::episode {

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

  Executive& executive() { return decision_.executive(); }
  const Executive& executive() const { return decision_.executive(); }
  bool finished() const { return executive().finished(); }
  bool code_failure() const { return executive().code_failure(); }
  std::vector<Event> take_events() { return executive().take_events(); }
  Statistics statistics() const;
  const std::vector<std::string>& arm_names() const { return names_; }
  /// Observes the scene without deciding (the Task Planner plans from it at the start).
  const SceneState& observe(double t, const std::vector<ArmInput>& arms,
                            std::vector<ObjectState> objects) {
    return decision_.observe(t, arms, std::move(objects));
  }
  /// The scene of the last MPC tick (arms as observed, objects).
  const SceneState& scene() const { return decision_.scene(); }
  /// Ticks between MPC ticks (dt / tick period).
  int mpc_every() const { return mpc_every_; }

 private:
  std::vector<std::string> names_;
  DecisionStage decision_;
  PlanningStage planning_;
  TrackingStage tracking_;
  int mpc_every_;
  long ticks_ = 0;
  std::optional<mpc::MpcSolution> last_;
  int last_id_ = 0;
};

}  // namespace narrate::episode
