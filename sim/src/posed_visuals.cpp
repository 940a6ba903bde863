#include "narrate/sim/posed_visuals.hpp"

#include <algorithm>

#include "narrate/core/error.hpp"
#include "narrate/sim/robot_visuals.hpp"

namespace narrate::sim {
namespace {

const RobotPosture* posture_of(const std::vector<RobotPosture>& postures, const std::string& name) {
  for (const auto& p : postures)
    if (p.robot == name) return &p;
  return nullptr;
}

Pose pose_of(const ObjectSpec& o, const std::vector<ObjectState>& objects) {
  for (const auto& s : objects)
    if (s.name == o.name) {
      Pose p;
      p.position = s.position;
      p.orientation =
          Quat(s.orientation[3], s.orientation[0], s.orientation[1], s.orientation[2]).normalized();
      return p;
    }
  return o.pose;
}

}  // namespace

std::vector<VisualShape> posed_robot_visuals(const SceneSpec& scene,
                                             const std::vector<RobotPosture>& postures) {
  for (const auto& p : postures) {
    const bool known = std::any_of(scene.robots.begin(), scene.robots.end(),
                                   [&](const RobotPlacement& r) { return r.name == p.robot; });
    if (!known) throw InputError("posture for robot '" + p.robot + "', which the scene lacks");
  }
  std::vector<VisualShape> out;
  for (const auto& r : scene.robots) {
    const RobotPosture* p = posture_of(postures, r.name);
    const std::vector<double> arm = p ? p->arm_q : (r.q0.empty() ? r.spec.home : r.q0);
    const std::vector<double> q =
        movable_positions(r.spec.description, r.spec.finger_joints, arm,
                          p ? p->gripper_width : 0.08, "robot '" + r.name + "'");
    for (auto& v : robot_visuals(r.spec.description, r.base, q)) out.push_back(std::move(v));
  }
  return out;
}

std::vector<VisualShape> posed_visuals(const SceneSpec& scene,
                                       const std::vector<RobotPosture>& postures,
                                       const std::vector<ObjectState>& objects) {
  std::vector<VisualShape> out = posed_robot_visuals(scene, postures);
  for (const auto& o : scene.objects) {
    const Pose at = pose_of(o, objects);
    for (const auto& part : o.parts) out.push_back({part.shape, at * part.pose, part.appearance});
  }
  return out;
}

}  // namespace narrate::sim
