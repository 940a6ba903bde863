#include "narrate/sim/posed_visuals.hpp"

#include <algorithm>

#include "narrate/core/error.hpp"

namespace narrate::sim {
namespace {

const RobotPosture* posture_of(const std::vector<RobotPosture>& postures, const std::string& name) {
  for (const auto& p : postures)
    if (p.robot == name) return &p;
  return nullptr;
}

// Every movable joint's position (movable_joints() order): the arm joints in order, each finger
// at half the opening.
std::vector<double> movable_positions(const RobotPlacement& r, const std::vector<double>& arm_q,
                                      double width) {
  const RobotDescription& d = r.spec.description;
  std::vector<double> q;
  std::size_t next = 0;
  for (int j : d.movable_joints()) {
    const auto& fingers = r.spec.finger_joints;
    if (std::find(fingers.begin(), fingers.end(), d.joints[j].name) != fingers.end()) {
      q.push_back(width / 2.0);
    } else {
      if (next >= arm_q.size())
        throw InputError("robot '" + r.name + "': " + std::to_string(arm_q.size()) +
                         " joint positions, but its arm has more joints");
      q.push_back(arm_q[next++]);
    }
  }
  if (next != arm_q.size())
    throw InputError("robot '" + r.name + "': " + std::to_string(arm_q.size()) +
                     " joint positions for " + std::to_string(next) + " arm joints");
  return q;
}

void add_robot(const RobotPlacement& r, const std::vector<double>& q,
               std::vector<VisualShape>& out) {
  const RobotDescription& d = r.spec.description;
  for (std::size_t l = 0; l < d.links.size(); ++l) {
    if (d.links[l].visuals.empty()) continue;
    const Pose link = r.base * d.link_pose(static_cast<int>(l), q);
    for (const auto& v : d.links[l].visuals)
      out.push_back({v.shape, link * v.origin, v.appearance});
  }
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
    add_robot(r, movable_positions(r, arm, p ? p->gripper_width : 0.08), out);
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
