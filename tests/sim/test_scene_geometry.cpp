// The geometry the simulator tells the planner: the scene state of every task scene carries each
// object's box, the pan's rim and radii, the sink's basin, the burner's radius, which object a
// frame belongs to, and each hand's box, all from the shapes the simulator builds.

#include <gtest/gtest.h>

#include "narrate/sim/bounds.hpp"
#include "narrate/sim/scenes.hpp"

namespace narrate::sim {
namespace {

SceneState state_of(Task task) { return build_world(make_scene(task, 3)).scene_state(); }

const ObjectState& object(const SceneState& s, const std::string& name) {
  const ObjectState* o = s.find(name);
  if (!o) throw std::runtime_error("no " + name + " in the scene");
  return *o;
}

TEST(SceneGeometry, ThePanAndTheSpongeOfMoveWet) {
  const SceneSpec spec = make_scene(Task::MoveWet, 3);
  const SceneState s = build_world(spec).scene_state();
  const ObjectGeometry& pan = object(s, "pan").geometry;
  // The same numbers the judges use (SceneGeometry), reached as data.
  EXPECT_DOUBLE_EQ(pan.rim_height, spec.geometry.pan_wall_height);
  EXPECT_DOUBLE_EQ(pan.floor_height, spec.geometry.pan_base_thickness);
  EXPECT_DOUBLE_EQ(pan.inner_radius, spec.geometry.pan_inner_radius);
  EXPECT_DOUBLE_EQ(pan.outer_radius, spec.geometry.pan_outer_radius);
  EXPECT_NEAR(pan.rim_height, 0.051, 1e-12);  // base 6 mm + wall 45 mm
  // Its box: the disc and wall (radius 0.12) and the handle along -x out to 0.246 m.
  EXPECT_NEAR(pan.box.centre.z(), 0.0255, 1e-9);
  EXPECT_NEAR(pan.box.half_extents.y(), 0.12, 1e-3);
  EXPECT_NEAR(pan.box.centre.x() - pan.box.half_extents.x(), -(0.12 + 0.13 - 0.004), 1e-9);
  const Box& sponge = object(s, "sponge").geometry.box;
  EXPECT_TRUE(sponge.centre.isZero(1e-12));
  EXPECT_TRUE(sponge.half_extents.isApprox(Vec3(0.045, 0.03, 0.017), 1e-12));
  const ObjectState& handle = object(s, "pan_handle");
  EXPECT_EQ(handle.parent, "pan");
  EXPECT_FALSE(handle.geometry.described());
  EXPECT_EQ(s.frames_of("pan"), std::vector<std::string>{"pan_handle"});
  const ObjectGeometry& sink = object(s, "sink").geometry;
  EXPECT_TRUE(sink.basin.half_extents.isApprox(spec.geometry.sink_inner_half, 1e-12));
  EXPECT_NEAR(sink.basin.centre.z(), -spec.geometry.sink_depth / 2, 1e-12);
  EXPECT_EQ(object(s, "sink_basin").parent, "sink");
}

TEST(SceneGeometry, CubesStoveAndBurner) {
  const SceneState cubes = state_of(Task::Stack);
  EXPECT_TRUE(object(cubes, "red_cube").geometry.box.half_extents.isApprox(Vec3::Constant(0.02)));
  EXPECT_EQ(object(cubes, "red_cube").geometry.rim_height, 0.0);  // not a container
  const SceneSpec steak = make_scene(Task::CookSteak, 3);
  const SceneState s = build_world(steak).scene_state();
  EXPECT_DOUBLE_EQ(object(s, "stove_burner").geometry.outer_radius, steak.geometry.burner_radius);
  EXPECT_EQ(object(s, "stove_burner").parent, "stove");
  EXPECT_EQ(s.frames_of("pan"), (std::vector<std::string>{"pan_handle_left", "pan_handle_right"}));
  // The steak's box: 0.12 long with its fat, 0.075 wide, 0.022 thick.
  EXPECT_TRUE(
      object(s, "steak").geometry.box.half_extents.isApprox(Vec3(0.06, 0.0375, 0.011), 1e-9));
}

TEST(SceneGeometry, TheHandOfEachArm) {
  // The Panda hand is a 0.06 x 0.2 x 0.053 box whose centre lies 3.15 cm below the flange; the
  // TCP is 10.34 cm below it, and the fingers (prismatic) are not part of the hand.
  const Box expected{Vec3(0, 0, 0.0315 - 0.1034), Vec3(0.03, 0.1, 0.0265)};
  for (Task task : {Task::Stack, Task::CookSteak}) {
    const SceneState s = state_of(task);
    for (const auto& a : s.arms) {
      EXPECT_TRUE(a.hand.centre.isApprox(expected.centre, 1e-9)) << a.hand.centre.transpose();
      EXPECT_TRUE(a.hand.half_extents.isApprox(expected.half_extents, 1e-9))
          << a.hand.half_extents.transpose();
    }
  }
  RobotSpec no_tcp = panda_spec();
  no_tcp.tcp_link = "no_such_link";
  EXPECT_FALSE(hand_box(no_tcp).described());
}

TEST(SceneGeometry, PartsBoxIgnoresPartsThatDoNotCollide) {
  ObjectPart solid, drawn;
  solid.shape = Shape::cylinder(0.1, 0.02);
  solid.pose.position = Vec3(0, 0, 0.01);
  drawn.shape = Shape::box(Vec3(5, 5, 5));
  drawn.collides = false;
  const Box b = parts_box({solid, drawn});
  EXPECT_TRUE(b.centre.isApprox(Vec3(0, 0, 0.01)));
  EXPECT_TRUE(b.half_extents.isApprox(Vec3(0.1, 0.1, 0.01)));
  EXPECT_FALSE(parts_box({drawn}).described());
}

}  // namespace
}  // namespace narrate::sim
