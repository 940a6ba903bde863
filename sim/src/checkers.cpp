// The EpisodeMonitor: the task's judge and the contact-and-knock monitor side by side, their
// findings combined into one verdict.

#include "narrate/sim/checkers.hpp"

#include <algorithm>

#include "judges/support.hpp"

namespace narrate::sim {
namespace {

Thresholds for_scene(Thresholds th, const SceneSpec& scene) {
  th.cube_edge = scene.geometry.cube_edge;
  return th;
}

// What the judge's task may move, less what the query keeps in place.
std::vector<std::string> targets_of(const TaskJudge& judge, const TaskQuery& query) {
  std::vector<std::string> t = judge.targets();
  for (const auto& k : query.keep) t.erase(std::remove(t.begin(), t.end(), k), t.end());
  return t;
}

}  // namespace

EpisodeMonitor::EpisodeMonitor(const SceneSpec& scene, TaskQuery query, Thresholds thresholds)
    : task_(scene.task),
      judge_(make_judge(scene, query, for_scene(thresholds, scene))),
      contacts_(targets_of(*judge_, query), for_scene(thresholds, scene)) {}

void EpisodeMonitor::observe(const Snapshot& s) {
  started_ = true;
  contacts_.observe(s);
  judge_->observe(s);
  last_ = s;
}

Verdict EpisodeMonitor::verdict() const {
  Verdict v;
  v.task = task_;
  if (!started_) {
    v.reasons.push_back("nothing was observed");
    judging::finish(v);
    return v;
  }
  judge_->verdict(last_, v);
  // Co alone does not fail the criteria; the success flag is about the task.
  const bool criteria = judging::criteria_met(v);
  contacts_.verdict(v);
  v.success = criteria && !v.collision;
  v.planning = !criteria;
  return v;
}

}  // namespace narrate::sim
