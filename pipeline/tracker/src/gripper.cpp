#include "narrate/tracker/gripper.hpp"

#include <cmath>

namespace narrate::tracker {

const char* to_string(GraspState s) {
  switch (s) {
    case GraspState::Unknown:
      return "unknown";
    case GraspState::Empty:
      return "empty";
    case GraspState::Holding:
      return "holding";
  }
  return "unknown";
}

GripperMonitor::GripperMonitor(GripperConfig config) : config_(config) {}

GripperCommand GripperMonitor::command(GripperAction action) {
  closing_ = action == GripperAction::Close;
  still_since_ = -1.0;
  state_ = GraspState::Unknown;
  if (closing_) return {0.0, config_.grasp_force};
  return {config_.open_width, config_.grasp_force};
}

GraspState GripperMonitor::update(double t, double width) {
  if (!std::isfinite(width) || !std::isfinite(t)) return state_ = GraspState::Unknown;
  const double speed =
      last_width_ < 0.0 || t <= last_t_ ? 0.0 : std::fabs(width - last_width_) / (t - last_t_);
  last_t_ = t;
  last_width_ = width;
  if (speed > config_.settle_speed) {
    still_since_ = -1.0;
    state_ = GraspState::Unknown;
    return state_;
  }
  if (still_since_ < 0.0) still_since_ = t;
  if (t - still_since_ < config_.settle_time) return state_;
  // Fingers at rest: closed on something when blocked before closing fully.
  state_ = closing_ && width > config_.closed_width ? GraspState::Holding : GraspState::Empty;
  return state_;
}

}  // namespace narrate::tracker
