#pragma once
// Test-side helpers for the judges: synthetic snapshots and static states built by hand, contacts
// between named sides, a judge fed by hand, and scenes with other cubes than the shipped four.

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "narrate/core/error.hpp"
#include "narrate/sim/checkers.hpp"

namespace narrate::sim::testing {

constexpr double kEdge = 0.04;

inline Pose at(double x, double y, double z, double yaw = 0.0) {
  return {Vec3(x, y, z), Quat(Eigen::AngleAxisd(yaw, Vec3::UnitZ()))};
}

/// A static state of the four shipped cubes.
inline StaticState cubes(const Pose& blue, const Pose& red, const Pose& green, const Pose& orange) {
  return {{{"blue_cube", blue}, {"red_cube", red}, {"green_cube", green}, {"orange_cube", orange}},
          {}};
}

/// Every reason of a verdict, "; "-separated.
inline std::string reasons(const Verdict& v) {
  std::string s;
  for (const auto& r : v.reasons) s += r + "; ";
  return s;
}

/// The first measure whose name contains `fragment`, nullptr when none.
inline const Measure* measure(const Verdict& v, const std::string& fragment) {
  for (const auto& m : v.measures)
    if (m.name.find(fragment) != std::string::npos) return &m;
  return nullptr;
}

inline ContactSide robot_side(const std::string& robot, const std::string& link, bool finger) {
  return {robot, link, BodyKind::Robot, finger};
}
inline ContactSide object_side(const std::string& name, BodyKind kind = BodyKind::Object) {
  return {name, "", kind, false};
}
inline Contact touch(const ContactSide& a, const ContactSide& b, double impulse = 0.0) {
  Contact c;
  c.a = a;
  c.b = b;
  c.normal_impulse = impulse;
  return c;
}

/// Both fingers of `robot` on `object`, each with a small impulse.
inline std::vector<Contact> held_by(const std::string& robot, const std::string& object) {
  return {touch(robot_side(robot, "panda_leftfinger", true), object_side(object), 0.04),
          touch(robot_side(robot, "panda_rightfinger", true), object_side(object), 0.04)};
}

/// A snapshot of `scene` with some objects moved (others stay at their scene poses, at rest).
inline Snapshot snap(const SceneSpec& scene, double t,
                     const std::vector<std::pair<std::string, Pose>>& moved,
                     const std::vector<Contact>& contacts) {
  Snapshot s;
  s.t = t;
  for (const auto& o : scene.objects) {
    BodyMotion m{o.name, o.pose, Vec3::Zero(), Vec3::Zero(), o.fixed()};
    for (const auto& [n, p] : moved)
      if (n == o.name) m.pose = p;
    s.objects.push_back(m);
  }
  for (const auto& r : scene.robots) {
    GripperSnapshot g;
    g.robot = r.name;
    g.finger_links = {"panda_leftfinger", "panda_rightfinger"};
    s.grippers.push_back(g);
  }
  s.contacts = contacts;
  return s;
}

/// A task's judge fed by hand: every snapshot observed, the verdict of the last one. The
/// verdict's success and Pl are the criteria alone (collisions are the ContactMonitor's).
class JudgeRun {
 public:
  explicit JudgeRun(const SceneSpec& scene, const TaskQuery& query = {},
                    const Thresholds& thresholds = {})
      : judge_(make_judge(scene, query, thresholds)) {}
  void observe(const Snapshot& s) {
    judge_->observe(s);
    last_ = s;
  }
  Verdict verdict() const {
    Verdict v;
    judge_->verdict(last_, v);
    bool ok = v.reasons.empty();
    for (const auto& m : v.measures) ok = ok && m.ok;
    v.success = ok;
    v.planning = !ok;
    return v;
  }
  std::vector<std::string> targets() const { return judge_->targets(); }

 private:
  std::unique_ptr<TaskJudge> judge_;
  Snapshot last_;
};

/// The judge's verdict of one final state (also its first snapshot).
inline Verdict judge_once(const SceneSpec& scene, const TaskQuery& query, const Snapshot& s) {
  JudgeRun run(scene, query);
  run.observe(s);
  return run.verdict();
}

/// The InputError message make_judge() gives for `scene` and `query`, empty when it takes them.
inline std::string judge_error(const SceneSpec& scene, const TaskQuery& query = {}) {
  try {
    make_judge(scene, query);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

/// `scene` with its cube `from` renamed `to` (another colour than the shipped four).
inline SceneSpec with_cube_renamed(SceneSpec scene, const std::string& from,
                                   const std::string& to) {
  for (auto& o : scene.objects)
    if (o.name == from) o.name = to;
  return scene;
}

/// `scene` with one more cube, a copy of `like` named `name` at `pose`.
inline SceneSpec with_extra_cube(SceneSpec scene, const std::string& like, const std::string& name,
                                 const Pose& pose) {
  ObjectSpec extra = *scene.object(like);
  extra.name = name;
  extra.pose = pose;
  scene.objects.push_back(extra);
  return scene;
}

/// `scene` without the object `name`.
inline SceneSpec without(SceneSpec scene, const std::string& name) {
  std::erase_if(scene.objects, [&](const ObjectSpec& o) { return o.name == name; });
  return scene;
}

}  // namespace narrate::sim::testing
