// What the three cube tasks (stack, pyramid, l) judge alike: the cubes taken from the scene, the
// cubes the query keeps where they were, at rest and released at the end; and the static check.

#include <algorithm>
#include <map>

#include "judges/judges.hpp"
#include "judges/support.hpp"
#include "narrate/core/error.hpp"

namespace narrate::sim {
namespace judging {
namespace {

std::map<std::string, Vec3> positions(const std::vector<ObjectPose>& objects) {
  std::map<std::string, Vec3> out;
  for (const auto& o : objects) out[o.name] = o.pose.position;
  return out;
}

std::string listed(const std::vector<std::string>& names) {
  std::string all;
  for (const auto& n : names) all += (all.empty() ? "" : ", ") + n;
  return all;
}

}  // namespace

CubeJudge::CubeJudge(std::vector<std::string> cubes, TaskQuery query, const Thresholds& thresholds)
    : cubes_(std::move(cubes)), query_(std::move(query)), th_(thresholds) {
  if (cubes_.empty()) throw InputError("the scene has no cube (no object named <colour>_cube)");
}

void CubeJudge::require_cube(const std::string& name, const std::string& role) const {
  if (std::find(cubes_.begin(), cubes_.end(), name) == cubes_.end())
    throw InputError("the query asks for " + name + " as " + role +
                     ", but the scene has no such cube (cubes: " + listed(cubes_) + ")");
}

void CubeJudge::observe(const Snapshot& s) {
  if (started_) return;
  started_ = true;
  for (const auto& o : s.objects) initial_.push_back({o.name, o.pose});
}

void CubeJudge::judge_static(const StaticState& state, Verdict& v) const {
  const auto pos = positions(state.objects);
  std::vector<Cube> cubes;
  for (const auto& name : cubes_) {
    const auto it = pos.find(name);
    if (it == pos.end())
      throw InputError("the state has no '" + name + "' (the task needs " + listed(cubes_) + ")");
    if (!it->second.allFinite()) throw InputError("'" + name + "': position is not finite");
    cubes.push_back({name, it->second});
  }
  shape(cubes, v);
  keep_checks(state, v);
}

void CubeJudge::keep_checks(const StaticState& state, Verdict& v) const {
  if (query_.keep.empty()) return;
  const auto now = positions(state.objects);
  const auto before = positions(state.initial);
  for (const auto& k : query_.keep) {
    const auto b = before.find(k);
    if (b == before.end())
      throw InputError("the query keeps '" + k +
                       "' at its original position: the state needs its \"initial\" pose");
    const auto n = now.find(k);
    if (n == now.end()) throw InputError("the state has no '" + k + "'");
    const Measure m = limit(k + " moved from its original position", (n->second - b->second).norm(),
                            kNone, th_.keep_still);
    if (!m.ok)
      v.reasons.push_back(k + " moved " + cm(m.value) + " (keep it within " + cm(th_.keep_still) +
                          ")");
    v.measures.push_back(m);
  }
}

void CubeJudge::verdict(const Snapshot& s, Verdict& v) const {
  StaticState st;
  for (const auto& o : s.objects) st.objects.push_back({o.name, o.pose});
  st.initial = initial_;
  judge_static(st, v);
  double speed = 0.0, spin = 0.0;
  for (const auto& c : cubes_)
    if (const BodyMotion* o = s.object(c)) {
      speed = std::max(speed, o->linear_velocity.norm());
      spin = std::max(spin, o->angular_velocity.norm());
    }
  const Measure rest = limit("fastest cube speed", speed, kNone, th_.rest_speed);
  const Measure rest_w = limit("fastest cube spin", spin, kNone, th_.rest_angular_speed);
  if (!rest.ok || !rest_w.ok) v.reasons.push_back("the cubes are not at rest");
  v.measures.push_back(rest);
  v.measures.push_back(rest_w);
  bool held = false;
  for (const auto& c : cubes_)
    held |= touching(s, c, [](const ContactSide& o) { return o.finger; });
  if (held) v.reasons.push_back("the gripper has not released the cubes");
}

double on_table_error(const Vec3& p, double e) { return std::abs(p.z() - e / 2); }

const Cube& find_cube(const std::vector<Cube>& cubes, const std::string& name) {
  for (const auto& c : cubes)
    if (c.name == name) return c;
  throw InputError("unknown cube '" + name + "'");
}

std::unique_ptr<CubeJudge> make_cube_judge(Task task, std::vector<std::string> cubes,
                                           const TaskQuery& query, const Thresholds& th) {
  switch (task) {
    case Task::Stack:
      return make_stack_judge(std::move(cubes), query, th);
    case Task::Pyramid:
      return make_pyramid_judge(std::move(cubes), query, th);
    case Task::L:
      return make_l_judge(std::move(cubes), query, th);
    default:
      return nullptr;
  }
}

}  // namespace judging

Verdict check_static(const SceneSpec& scene, const TaskQuery& query, const StaticState& state,
                     const Thresholds& th) {
  const auto judge = judging::make_cube_judge(scene.task, cube_names(scene), query, th);
  if (!judge)
    throw InputError("a static state judges the cube tasks only (stack, pyramid, l), not " +
                     task_name(scene.task));
  Verdict v;
  v.task = scene.task;
  judge->judge_static(state, v);
  judging::finish(v);
  return v;
}

Verdict check_static(Task task, const TaskQuery& query, const StaticState& state,
                     const Thresholds& th) {
  if (task != Task::Stack && task != Task::Pyramid && task != Task::L)
    throw InputError("a static state judges the cube tasks only (stack, pyramid, l), not " +
                     task_name(task));
  return check_static(make_scene(task, 0), query, state, th);
}

}  // namespace narrate::sim
