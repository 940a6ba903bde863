#pragma once
// One judge per task (DESIGN §4): it watches an episode step by step and says at the end whether
// the task's success criteria are met. Collisions and knocked objects are not a judge's business:
// the ContactMonitor (contact_monitor.hpp) watches those for every task.

#include <memory>
#include <string>
#include <vector>

#include "narrate/sim/scenes.hpp"
#include "narrate/sim/snapshot.hpp"
#include "narrate/sim/task_query.hpp"
#include "narrate/sim/thresholds.hpp"
#include "narrate/sim/verdict.hpp"

namespace narrate::sim {

/// A task's success criteria, judged from an episode's snapshots.
class TaskJudge {
 public:
  virtual ~TaskJudge() = default;
  /// Every physics step, the first one included (it gives the initial poses).
  virtual void observe(const Snapshot& snapshot) = 0;
  /// The criteria at the final snapshot: appends a measure per criterion and a reason for each
  /// unmet one.
  virtual void verdict(const Snapshot& final, Verdict& v) const = 0;
  /// Objects the task may move; any other movable object moved counts as knocked.
  virtual std::vector<std::string> targets() const = 0;
};

/// The judge of the scene's task, with the scene's own cubes and objects. Throws InputError when
/// the query names a cube or object the scene does not have, or the scene lacks what the task
/// needs (the sponge, the sink, ...).
std::unique_ptr<TaskJudge> make_judge(const SceneSpec& scene, const TaskQuery& query,
                                      const Thresholds& thresholds = {});

/// The scene's cubes: its movable objects named `<colour>_cube`, in the scene's order.
std::vector<std::string> cube_names(const SceneSpec& scene);

}  // namespace narrate::sim
