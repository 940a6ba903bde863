#pragma once
// The contact-and-knock monitor every episode runs, whatever the task: robot contact events with
// their impulses, grasps, and non-target objects knocked out of place; from them the Co flag.

#include <string>
#include <string_view>
#include <vector>

#include "narrate/sim/snapshot.hpp"
#include "narrate/sim/thresholds.hpp"
#include "narrate/sim/verdict.hpp"

namespace narrate::sim {

/// True when two fingers of one gripper touch `object` in the snapshot.
bool grasped(const Snapshot& snapshot, std::string_view object);

/// Watches contacts and object motion step by step; at the end, Co: a robot link touching
/// anything but its grasp target (or brushing a fixture with a fingertip) with a real impulse, or
/// a non-target object moved more than `knocked`.
class ContactMonitor {
 public:
  /// `targets`: the objects the task may move.
  ContactMonitor(std::vector<std::string> targets, const Thresholds& thresholds);
  /// Feed every physics step (contacts are per step); the first call sets the initial poses.
  void observe(const Snapshot& snapshot);
  /// Appends the knock and the collision-event measures; sets Co and says what collided.
  void verdict(Verdict& v) const;
  const std::vector<std::string>& targets() const { return targets_; }

 private:
  /// Continuous contact of one robot link with one body.
  struct ContactEvent {
    std::string robot, link, other;
    BodyKind other_kind = BodyKind::Object;
    bool finger = false;
    double start = 0.0, end = 0.0, impulse = 0.0;
  };
  /// An object held by two fingers of one gripper, from start to end.
  struct Grasp {
    std::string robot, object;
    double start = 0.0, end = 0.0;
  };

  void observe_knocks(const Snapshot& s);
  void observe_events(const Snapshot& s);
  void observe_grasps(const Snapshot& s);
  bool excused(const ContactEvent& e, const std::vector<Grasp>& grasps) const;

  std::vector<std::string> targets_;
  Thresholds th_;
  bool started_ = false;
  std::vector<BodyMotion> initial_;
  std::vector<ContactEvent> open_events_, events_;
  std::vector<Grasp> open_grasps_, grasps_;
  double max_knock_ = 0.0;
  std::string max_knock_object_;
};

}  // namespace narrate::sim
