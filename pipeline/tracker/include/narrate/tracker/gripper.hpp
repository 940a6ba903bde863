#pragma once
// Gripper actions as commands, and grasp detection from the finger width.

#include <string>

#include "narrate/core/gripper_action.hpp"

namespace narrate::tracker {

using narrate::GripperAction;

/// A command for the hardware/simulator: move the fingers to `width`, squeezing with at most
/// `max_force` once blocked.
struct GripperCommand {
  double width = 0.08;     ///< m, 0 .. 0.08 for the Panda hand
  double max_force = 0.0;  ///< N
};

/// Whether the gripper holds something.
enum class GraspState { Unknown, Empty, Holding };
const char* to_string(GraspState s);

/// Settings of grasp detection.
struct GripperConfig {
  double open_width = 0.08;
  double grasp_force = 40.0;    ///< N
  double closed_width = 0.004;  ///< fully closed (nothing between the fingers) below this
  double settle_speed = 0.005;  ///< m/s: fingers counted as stopped below this
  double settle_time = 0.05;    ///< s stopped before a verdict
};

/// Turns actions into commands and the measured finger width into a grasp state.
class GripperMonitor {
 public:
  explicit GripperMonitor(GripperConfig config = {});
  GripperCommand command(GripperAction action);
  /// Call every control step with the measured finger opening.
  GraspState update(double t, double width);
  GraspState state() const { return state_; }
  bool closing() const { return closing_; }

 private:
  GripperConfig config_;
  bool closing_ = false;
  double last_t_ = 0.0, last_width_ = -1.0, still_since_ = -1.0;
  GraspState state_ = GraspState::Unknown;
};

}  // namespace narrate::tracker
