// Grasps that must hold while carrying: a cube, the sponge and a pan handle, picked with a
// scripted joint-space PD (the Cartesian tracker comes elsewhere).

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "helpers.hpp"
#include "narrate/sim/scenes.hpp"

namespace narrate::sim {
namespace {

using testing::down;
using testing::JointPd;
using testing::move_tcp;

// A gripper yaw that closes the fingers across the object: its yaw reduced to the object's
// symmetry period (90 deg for a cube, 180 deg for a box or a handle), near the ready posture.
double grasp_yaw(double object_yaw, double period) { return std::remainder(object_yaw, period); }

struct Carry {
  double lift_height = 0.0;  // object rise, m
  double slip = 0.0;         // largest change of the object's position in the TCP frame, m
  double width = 0.0;        // gripper width while carrying
  double tilt = 0.0;         // object tilt at the end, rad
};

// Picks `object` at grasp pose `grasp` (TCP), lifts by `lift` and carries by `carry`.
Carry pick_and_carry(World& w, const std::string& robot, const std::string& object,
                     const Pose& grasp, double force, const Vec3& lift, const Vec3& carry) {
  const JointPd pd = JointPd::panda();
  Pose above = grasp;
  above.position.z() += 0.12;
  move_tcp(w, robot, above, 1.5, pd, 0.2);
  move_tcp(w, robot, grasp, 1.0, pd, 0.3);
  const auto q_grasp = w.joint_state(robot).position;
  w.set_gripper(robot, {0.0, force});
  for (int i = 0; i < 700; ++i) {
    w.set_joint_torques(robot, pd.torques(w, robot, q_grasp));
    w.step();
  }
  const double z0 = w.object_pose(object).position.z();
  const Vec3 in_tcp0 = (w.tcp_pose(robot).inverse() * w.object_pose(object)).position;
  Carry c;
  auto track = [&] {
    const Vec3 in_tcp = (w.tcp_pose(robot).inverse() * w.object_pose(object)).position;
    c.slip = std::max(c.slip, (in_tcp - in_tcp0).norm());
  };
  Pose up = grasp;
  up.position += lift;
  move_tcp(w, robot, up, 1.5, pd, 0.2, track);
  Pose away = up;
  away.position += carry;
  move_tcp(w, robot, away, 1.5, pd, 0.5, track);
  c.lift_height = w.object_pose(object).position.z() - z0;
  c.width = w.gripper(robot).width;
  c.tilt = w.object_pose(object).tilt();
  return c;
}

TEST(Grasp, CubeHoldsWhileCarried) {
  const SceneSpec scene = make_scene(Task::Stack, 3);
  World w = build_world(scene);
  const Pose cube = w.object_pose("red_cube");
  const Pose grasp{cube.position, down(grasp_yaw(cube.yaw(), std::numbers::pi / 2))};
  const Carry c =
      pick_and_carry(w, "panda", "red_cube", grasp, 40.0, Vec3(0, 0, 0.2), Vec3(0.05, -0.15, 0.0));
  EXPECT_GT(c.lift_height, 0.18);
  EXPECT_LT(c.slip, 0.005);
  EXPECT_NEAR(c.width, 0.04, 0.003);  // the cube is between the fingers
}

// The two fingers move as one, as the Franka Hand's and the 2F-85's (one actuator drives both):
// a push on one finger moves the other too, so a held object stays centred between them.
// Fingers driven each on its own would let the pushed one go alone.
TEST(Grasp, TheFingersMoveAsOne) {
  World w = build_world(make_scene(Task::Stack, 3));
  const auto q = w.joint_state("panda").position;
  const JointPd pd = JointPd::panda();
  w.set_gripper("panda", {0.06, 40.0});
  for (int i = 0; i < 600; ++i) {
    w.set_joint_torques("panda", pd.torques(w, "panda", q));
    w.step();
  }
  auto finger_offsets = [&] {
    const Pose tcp = w.tcp_pose("panda");
    return std::pair{(tcp.inverse() * w.link_pose("panda", "panda_leftfinger")).position.y(),
                     (tcp.inverse() * w.link_pose("panda", "panda_rightfinger")).position.y()};
  };
  const auto [left0, right0] = finger_offsets();
  ASSERT_NEAR(left0 - right0, 0.06, 1e-3) << "the premise: the gripper is at 6 cm";
  // 120 N outwards on the left finger, more than both fingers' 40 N: it gives way, and so does the
  // right one, by as much.
  for (int i = 0; i < 300; ++i) {
    w.set_external_force("panda", "panda_leftfinger",
                         w.tcp_pose("panda").orientation * Vec3(0.0, 120.0, 0.0));
    w.set_joint_torques("panda", pd.torques(w, "panda", q));
    w.step();
  }
  const auto [left, right] = finger_offsets();
  EXPECT_GT(left - left0, 0.005) << "the push opened the left finger";
  EXPECT_GT(right0 - right, 0.005) << "the right finger followed it";
  EXPECT_NEAR(left, -right, 2e-3) << "by as much (both at their stops, the push beyond them)";
}

TEST(Grasp, TooWeakAGripLosesTheCube) {
  // The same pick with a 0.2 N grip: friction cannot carry the cube, and the test sees it.
  World w = build_world(make_scene(Task::Stack, 3));
  const Pose cube = w.object_pose("red_cube");
  const Pose grasp{cube.position, down(grasp_yaw(cube.yaw(), std::numbers::pi / 2))};
  const Carry c =
      pick_and_carry(w, "panda", "red_cube", grasp, 0.2, Vec3(0, 0, 0.2), Vec3(0.05, -0.15, 0.0));
  EXPECT_LT(c.lift_height, 0.02);
  EXPECT_GT(c.slip, 0.1);
}

TEST(Grasp, SpongeHoldsWhileCarried) {
  World w = build_world(make_scene(Task::Clean, 3));
  const Pose sp = w.object_pose("sponge");
  const Pose grasp{sp.position, down(grasp_yaw(sp.yaw(), std::numbers::pi))};
  const Carry c =
      pick_and_carry(w, "panda", "sponge", grasp, 40.0, Vec3(0, 0, 0.2), Vec3(0.05, -0.15, 0.0));
  EXPECT_GT(c.lift_height, 0.18);
  EXPECT_LT(c.slip, 0.005);
  EXPECT_NEAR(c.width, 0.06, 0.003);
}

TEST(Grasp, PanHandleHoldsWhileCarried) {
  // One hand on the handle of the 0.6 kg pan: weight and lever twist the grip.
  World w = build_world(make_scene(Task::Clean, 3));
  const Pose h = w.object_frame("pan", "handle");
  const Pose grasp{h.position, down(grasp_yaw(h.yaw(), std::numbers::pi))};
  const Carry c =
      pick_and_carry(w, "panda", "pan", grasp, 70.0, Vec3(0, 0, 0.15), Vec3(0.0, 0.1, 0.0));
  EXPECT_GT(c.lift_height, 0.12);
  EXPECT_LT(c.slip, 0.005);
  EXPECT_LT(c.tilt, 5.0 * std::numbers::pi / 180.0);
}

TEST(Grasp, TwoArmsCarryThePanByItsHandles) {
  World w = build_world(make_scene(Task::CookSteak, 5));
  const JointPd pd = JointPd::panda();
  auto goal = [&](const std::string& robot, const std::string& handle, const Vec3& offset) {
    const Pose h = w.object_frame("pan", handle);
    const Pose target{h.position + offset, down(grasp_yaw(h.yaw(), std::numbers::pi))};
    const auto q = testing::solve_ik(w, robot, target, w.joint_state(robot).position);
    EXPECT_TRUE(q.has_value()) << robot;
    return std::make_pair(robot, q.value_or(w.joint_state(robot).position));
  };
  const Vec3 up(0, 0, 0.1);
  testing::move_arms(w, {goal("left", "handle_left", up), goal("right", "handle_right", up)}, 1.5,
                     pd, 0.2);
  testing::move_arms(
      w, {goal("left", "handle_left", Vec3::Zero()), goal("right", "handle_right", Vec3::Zero())},
      1.0, pd, 0.3);
  w.set_gripper("left", {0.0, 70.0});
  w.set_gripper("right", {0.0, 70.0});
  testing::hold_arms(w, {"left", "right"}, 0.7, pd);
  const Pose pan0 = w.object_pose("pan");
  double max_tilt = 0.0;
  auto watch = [&] { max_tilt = std::max(max_tilt, w.object_pose("pan").tilt()); };
  // Lift together by 12 cm, carry 10 cm towards the stove, and put it down again.
  auto shifted = [&](const std::string& robot, const Vec3& d) {
    Pose t = w.tcp_pose(robot);
    t.position += d;
    const auto q = testing::solve_ik(w, robot, t, w.joint_state(robot).position);
    EXPECT_TRUE(q.has_value());
    return std::make_pair(robot, q.value_or(w.joint_state(robot).position));
  };
  testing::move_arms(w, {shifted("left", Vec3(0, 0, 0.12)), shifted("right", Vec3(0, 0, 0.12))},
                     1.5, pd, 0.3, watch);
  const double lifted = w.object_pose("pan").position.z() - pan0.position.z();
  testing::move_arms(w, {shifted("left", Vec3(0.1, 0, 0)), shifted("right", Vec3(0.1, 0, 0))}, 1.5,
                     pd, 0.3, watch);
  const Pose carried = w.object_pose("pan");
  EXPECT_GT(lifted, 0.10);
  EXPECT_NEAR(carried.position.x() - pan0.position.x(), 0.1, 0.02);
  EXPECT_LT(max_tilt, 5.0 * std::numbers::pi / 180.0);
  EXPECT_NEAR(w.gripper("left").width, 0.022, 0.003);
  EXPECT_NEAR(w.gripper("right").width, 0.022, 0.003);
}

}  // namespace
}  // namespace narrate::sim
