// The contact-and-knock monitor every episode runs: robot contact events with impulses, grasps
// excusing the contacts around them, fingertips brushing fixtures, knocked non-targets.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "judge_helpers.hpp"

namespace narrate::sim {
namespace {

using ::testing::HasSubstr;
using namespace testing;  // the judges' test helpers (judge_helpers.hpp)

const SceneSpec& stack_scene() {
  static const SceneSpec scene = make_scene(Task::Stack, 1);
  return scene;
}

// The monitor fed `steps` snapshots at 1 ms from `make(i)`; its verdict.
template <class Make>
Verdict monitored(const std::vector<std::string>& targets, int steps, Make&& make) {
  ContactMonitor m(targets, Thresholds{});
  for (int i = 0; i < steps; ++i) m.observe(make(i));
  Verdict v;
  m.verdict(v);
  return v;
}

TEST(ContactMonitor, ArmToArmContactWithAnImpulseIsCo) {
  const SceneSpec scene = make_scene(Task::CookSteak, 1);
  const Verdict v = monitored({"pan", "steak"}, 50, [&](int i) {
    return snap(scene, i * 1e-3, {},
                {touch(robot_side("left", "panda_link5", false),
                       robot_side("right", "panda_link6", false), 0.002)});
  });
  EXPECT_TRUE(v.collision);
  ASSERT_FALSE(v.collisions.empty());
  EXPECT_THAT(v.collisions[0], HasSubstr("left/panda_link5 hit right"));
  EXPECT_EQ(measure(v, "collision events")->value, 1.0);
}

TEST(ContactMonitor, ALightTouchIsNoCollision) {
  // 0.1 ms of 5 N: 0.0005 N s, under the 0.01 N s of a contact event.
  const Verdict v = monitored({}, 20, [&](int i) {
    std::vector<Contact> c;
    if (i == 5)
      c.push_back(touch(robot_side("panda", "panda_link7", false), object_side("red_cube"), 5e-4));
    return snap(stack_scene(), i * 1e-3, {}, c);
  });
  EXPECT_FALSE(v.collision);
  EXPECT_EQ(measure(v, "collision events")->value, 0.0);
}

TEST(ContactMonitor, FingertipsMayBrushTheTableButNotPressOnIt) {
  auto run = [&](double impulse_per_step) {
    return monitored({}, 100, [&](int i) {
      return snap(stack_scene(), i * 1e-3, {},
                  {touch(robot_side("panda", "panda_leftfinger", true),
                         object_side("table", BodyKind::Fixture), impulse_per_step)});
    });
  };
  EXPECT_FALSE(run(0.001).collision);  // 1 N for 0.1 s
  EXPECT_TRUE(run(0.01).collision);    // 10 N for 0.1 s
}

TEST(ContactMonitor, ContactsAroundAGraspBelongToIt) {
  // A finger touches the cube from 0.2 to 0.4 s; both fingers close on it at `grasp_at`.
  auto run = [&](double grasp_at) {
    return monitored({"red_cube"}, 3000, [&](int i) {
      std::vector<Contact> c;
      if (i >= 200 && i < 400)
        c.push_back(
            touch(robot_side("panda", "panda_leftfinger", true), object_side("red_cube"), 0.001));
      if (i >= grasp_at * 1000) c = held_by("panda", "red_cube");
      return snap(stack_scene(), i * 1e-3, {}, c);
    });
  };
  EXPECT_FALSE(run(0.9).collision);  // within the grasp window of 1 s
  const Verdict early = run(2.0);    // 1.6 s before the grasp: a collision of its own
  EXPECT_TRUE(early.collision);
  EXPECT_THAT(early.collisions[0], HasSubstr("panda/panda_leftfinger hit red_cube at t = 0.2 s"));
}

TEST(ContactMonitor, OnlyNonTargetsAreKnocked) {
  const Pose green = stack_scene().object("green_cube")->pose;
  auto run = [&](const std::vector<std::string>& targets, double moved) {
    return monitored(targets, 10, [&](int i) {
      Pose p = green;
      p.position.x() += moved * i / 9.0;
      return snap(stack_scene(), i * 1e-3, {{"green_cube", p}}, {});
    });
  };
  const Verdict knocked = run({"red_cube"}, 0.03);
  EXPECT_TRUE(knocked.collision);
  EXPECT_THAT(knocked.collisions[0], HasSubstr("green_cube was knocked 3 cm"));
  EXPECT_NEAR(measure(knocked, "most displaced non-target")->value, 0.03, 1e-12);
  EXPECT_FALSE(run({"red_cube"}, 0.015).collision);  // within 2 cm
  EXPECT_FALSE(run({"green_cube"}, 0.3).collision);  // a target may travel
}

TEST(ContactMonitor, GraspedNeedsTwoFingersOfOneGripper) {
  const SceneSpec& scene = stack_scene();
  EXPECT_TRUE(grasped(snap(scene, 0, {}, held_by("panda", "red_cube")), "red_cube"));
  EXPECT_FALSE(grasped(snap(scene, 0, {}, held_by("panda", "red_cube")), "blue_cube"));
  const std::vector<Contact> one{
      touch(robot_side("panda", "panda_leftfinger", true), object_side("red_cube"))};
  EXPECT_FALSE(grasped(snap(scene, 0, {}, one), "red_cube"));
  EXPECT_FALSE(
      grasped(snap(scene, 0, {},
                   {touch(robot_side("panda", "panda_link7", false), object_side("red_cube")),
                    touch(robot_side("panda", "panda_hand", false), object_side("red_cube"))}),
              "red_cube"));
}

}  // namespace
}  // namespace narrate::sim
