// The shapes a camera participant renders from published state are the simulator's own: the
// robots' forward kinematics and the objects' poses put every shape where the world has it.

#include <gtest/gtest.h>

#include "narrate/core/error.hpp"
#include "narrate/sim/posed_visuals.hpp"
#include "narrate/sim/world.hpp"

namespace narrate::sim {
namespace {

// The largest distance between corresponding shapes' positions, and whether the lists match.
double largest_offset(const std::vector<VisualShape>& a, const std::vector<VisualShape>& b) {
  if (a.size() != b.size()) return 1e9;
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    worst = std::max(worst, (a[i].pose.position - b[i].pose.position).norm());
    worst = std::max(worst, a[i].pose.orientation.angularDistance(b[i].pose.orientation));
  }
  return worst;
}

std::vector<RobotPosture> postures_of(const World& world) {
  std::vector<RobotPosture> out;
  for (const auto& name : world.robot_names())
    out.push_back({name, world.joint_state(name).position, world.gripper(name).width});
  return out;
}

TEST(PosedVisuals, MatchTheWorldsShapesAfterTheArmsAndObjectsMoved) {
  for (const Task task : {Task::Stack, Task::CookSteak}) {
    const SceneSpec scene = make_scene(task, 3);
    World world = build_world(scene);
    for (const auto& r : world.robot_names()) {
      std::vector<double> q = world.joint_state(r).position;
      for (double& v : q) v += 0.1;
      world.set_joint_positions(r, q);
    }
    world.step(20);
    const auto posed = posed_visuals(scene, postures_of(world), world.scene_state().objects);
    const auto truth = world.visuals();
    ASSERT_FALSE(truth.empty());
    // Fingers stand at half the opening each; the simulated ones may differ by a hair.
    EXPECT_LT(largest_offset(posed, truth), 1e-4) << task_name(task);
  }
}

TEST(PosedVisuals, RefuseAnUnknownRobotOrAWrongNumberOfJoints) {
  const SceneSpec scene = make_scene(Task::Stack, 1);
  EXPECT_THROW(posed_visuals(scene, {{"nobody", {}, 0.08}}, {}), InputError);
  EXPECT_THROW(posed_visuals(scene, {{scene.robots[0].name, {0.0, 0.0}, 0.08}}, {}), InputError);
}

}  // namespace
}  // namespace narrate::sim
