#pragma once
// What a robot participant drives, whichever robot it is: the simulated cell
// (runner::SimulatedEpisode) or the mock robot (runner::MockCell). The participant's lockstep or
// free-running loop calls these, one thread at a time.

#include <vector>

#include "narrate/core/scene.hpp"
#include "narrate/episode/stages.hpp"
#include "narrate/runner/in_process.hpp"

namespace narrate::runner {

/// A robot side's arms (and, for the simulator, its objects and judge) behind one interface.
class RobotWorld {
 public:
  virtual ~RobotWorld() = default;
  /// Measured joint states and gripper widths, in the cell description's arm order.
  virtual std::vector<episode::ArmInput> inputs() const = 0;
  /// The objects now (ground truth); none for a robot that knows no objects.
  virtual std::vector<ObjectState> objects() const = 0;
  /// Torques and gripper commands for the next step; throws InputError (nothing applied) for
  /// commands that do not fit the arms.
  virtual void apply(const std::vector<episode::ArmOutput>& out) = 0;
  /// Every arm holds its posture (no controller runs).
  virtual void hold_arms() = 0;
  virtual void step() = 0;           ///< one control period
  virtual double time() const = 0;   ///< s since the start
  virtual bool over() const = 0;     ///< the time limit, or settled after the plan
  virtual void mark_finished() = 0;  ///< the plan is done: settle, then end
  /// The wall clock of the episode starts now (tick 0), for its real-time factor.
  virtual void start_clock() = 0;
  /// The verdict and the robot side's figures; the caller adds the plan's and the loop's.
  virtual RunResult result(bool code_failure, bool plan_finished) const = 0;
};

}  // namespace narrate::runner
