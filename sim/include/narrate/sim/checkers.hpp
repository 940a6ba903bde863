#pragma once
// Judging episodes (DESIGN §4): the EpisodeMonitor composes the task's judge (judge.hpp: success
// from the final snapshot and, for the contact-rich and two-arm tasks, from the whole episode)
// with the contact-and-knock monitor every task runs (contact_monitor.hpp: Co). Pl = criteria
// unmet. Every threshold lives in Thresholds (thresholds.hpp); the query is read by parse_query
// (task_query.hpp).

#include <memory>
#include <string>
#include <vector>

#include "narrate/sim/contact_monitor.hpp"
#include "narrate/sim/judge.hpp"
#include "narrate/sim/scenes.hpp"
#include "narrate/sim/snapshot.hpp"
#include "narrate/sim/task_query.hpp"
#include "narrate/sim/thresholds.hpp"
#include "narrate/sim/verdict.hpp"

namespace narrate::sim {

/// One object's pose in a static state.
struct ObjectPose {
  std::string name;
  Pose pose;
};

/// A static world state (objects at rest), optionally with the starting poses.
struct StaticState {
  std::vector<ObjectPose> objects;
  std::vector<ObjectPose> initial;
};

/// Judges a static state of a cube task (stack, pyramid, l) with the scene's cubes. Throws
/// InputError on another task, when a cube the task needs is missing from the state, or when the
/// query names a cube the scene does not have.
Verdict check_static(const SceneSpec& scene, const TaskQuery& query, const StaticState& state,
                     const Thresholds& thresholds = {});
/// The same with the task's own scene (its cubes: blue, red, green, orange).
Verdict check_static(Task task, const TaskQuery& query, const StaticState& state,
                     const Thresholds& thresholds = {});

/// Watches an episode step by step and judges it at the end: the task's judge says whether the
/// criteria are met (Pl when not), the contact monitor whether anything collided (Co); success
/// is the criteria met without Co.
class EpisodeMonitor {
 public:
  /// Throws InputError as make_judge() does.
  EpisodeMonitor(const SceneSpec& scene, TaskQuery query, Thresholds thresholds = {});
  /// Feed every physics step (contacts are per step); the first call sets the initial poses.
  void observe(const Snapshot& snapshot);
  /// The verdict at the last observed snapshot.
  Verdict verdict() const;
  /// Objects the task may move (all others count as knocked beyond `knocked`).
  const std::vector<std::string>& targets() const { return contacts_.targets(); }

 private:
  Task task_;
  std::unique_ptr<TaskJudge> judge_;
  ContactMonitor contacts_;
  bool started_ = false;
  Snapshot last_;
};

}  // namespace narrate::sim
