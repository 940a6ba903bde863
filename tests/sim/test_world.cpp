// The parts of World beside the arms' physics (test_robot.cpp): objects built from ObjectSpec
// (bad specs named, mass on the colliding parts only, the object frame kept apart from the
// centre of mass, fixtures that never move), the views (contacts, snapshots, visuals) and arm
// control requests (hold, external force, placing the arm).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <set>
#include <utility>

#include "common/error_of.hpp"
#include "helpers.hpp"
#include "narrate/core/error.hpp"
#include "narrate/sim/scenes.hpp"

namespace narrate::sim {
namespace {

using ::testing::HasSubstr;
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = std::numbers::pi;

Pose at(double x, double y, double z) { return {Vec3(x, y, z), Quat::Identity()}; }

ObjectSpec floor_fixture() {
  ObjectSpec f;
  f.name = "floor";
  f.parts.push_back({"top", Shape::box(Vec3(2.0, 2.0, 0.1)), at(0, 0, -0.05), {}, true});
  return f;
}

ObjectSpec box(const std::string& name, const Pose& pose, double edge = 0.05, double mass = 0.2) {
  ObjectSpec b;
  b.name = name;
  b.mass = mass;
  b.pose = pose;
  b.parts.push_back({"body", Shape::box(Vec3::Constant(edge)), Pose{}, {}, true});
  return b;
}

template <typename F>
std::string error_of(F&& f) {
  return narrate::testing::input_error_of(std::forward<F>(f));
}

TEST(WorldObjects, BadSpecsAreRefusedWithTheObjectsName) {
  World w;
  w.add_object(floor_fixture());
  w.add_object(box("crate", at(0, 0, 0.025)));
  EXPECT_THAT(error_of([&] { w.add_object(box("crate", at(0.3, 0, 0.025))); }),
              HasSubstr("'crate' is already in the world"));
  EXPECT_THAT(error_of([&] { w.add_object(box("", at(0.3, 0, 0.025))); }), HasSubstr("a name"));
  EXPECT_THAT(error_of([&] { w.add_object(box("heavy", at(0.3, 0, 0.025), 0.05, kNan)); }),
              HasSubstr("'heavy': mass is not finite"));
  EXPECT_THAT(error_of([&] { w.add_object(box("lost", at(kNan, 0, 0.025))); }),
              HasSubstr("'lost': pose is not finite"));
  ObjectSpec ghost = box("ghost", at(0.3, 0, 0.025));
  ghost.parts[0].collides = false;
  EXPECT_THAT(error_of([&] { w.add_object(ghost); }),
              HasSubstr("'ghost': a movable object needs colliding parts"));
  EXPECT_EQ(w.object_names(), (std::vector<std::string>{"floor", "crate"}));
  EXPECT_THAT(error_of([&] { w.object_pose("crat"); }), HasSubstr("objects: floor, crate"));
}

TEST(WorldObjects, TheObjectFrameIsKeptApartFromTheCentreOfMass) {
  // The only part sits 10 cm beside the object frame; the frame is what is reported.
  World w;
  w.add_object(floor_fixture());
  ObjectSpec b = box("offset", at(0.2, -0.1, 0.025));
  b.parts[0].pose = at(0.1, 0, 0);
  b.frames.push_back({"grip", at(0.1, 0, 0.025), 0.02, {}});
  w.add_object(b);
  w.step(500);
  const Pose p = w.object_pose("offset");
  EXPECT_LT((p.position - b.pose.position).norm(), 1e-4);
  EXPECT_LT(p.tilt(), 1e-3);
  EXPECT_LT((w.object_frame("offset", "grip").position - Vec3(0.3, -0.1, 0.05)).norm(), 1e-4);
  EXPECT_THAT(error_of([&] { w.object_frame("offset", "handle"); }),
              HasSubstr("'offset' has no frame 'handle'"));
}

TEST(WorldObjects, ADrawnOnlyPartCarriesNoMassAndDoesNotCollide) {
  // A heavy-looking part hanging 20 cm to one side: were it massive, the box would tip over;
  // were it solid, it would rest on the floor instead of hanging through it.
  World w;
  w.add_object(floor_fixture());
  ObjectSpec b = box("lamp", at(0, 0, 0.025));
  b.parts.push_back({"shade", Shape::box(Vec3(0.2, 0.2, 0.2)), at(0.2, 0, -0.05), {}, false});
  w.add_object(b);
  w.step(1000);
  EXPECT_LT(w.object_pose("lamp").tilt(), 1e-3);
  EXPECT_NEAR(w.object_pose("lamp").position.z(), 0.025, 1e-3);
  EXPECT_EQ(w.visuals().size(), 3u);  // the floor's top, the box and its shade
}

TEST(WorldObjects, FixturesNeverMoveAndTeleportsAreChecked) {
  World w;
  w.add_object(floor_fixture());
  w.add_object(box("crate", at(0, 0, 0.3)));
  EXPECT_THAT(error_of([&] { w.set_object_pose("floor", at(0, 0, 1)); }),
              HasSubstr("'floor' is a fixture and cannot move"));
  EXPECT_THAT(error_of([&] { w.set_object_pose("crate", at(0, kNan, 0)); }),
              HasSubstr("'crate': pose is not finite"));
  w.step(600);  // the crate falls onto the floor and lands
  EXPECT_NEAR(w.object_pose("crate").position.z(), 0.025, 1e-3);
  EXPECT_EQ(w.object_pose("floor").position, Vec3::Zero());
  EXPECT_TRUE(w.object_motion("floor").fixed);
  w.set_object_pose("crate", at(0.5, 0, 0.025));
  const BodyMotion m = w.object_motion("crate");
  EXPECT_EQ(m.pose.position, Vec3(0.5, 0, 0.025));
  EXPECT_EQ(m.linear_velocity, Vec3::Zero());
}

TEST(WorldViews, ARestingBoxPressesOnTheFloorWithItsWeight) {
  World w;
  w.add_object(floor_fixture());
  w.add_object(box("crate", at(0, 0, 0.025), 0.05, 0.2));
  w.step(800);
  double impulse = 0.0;
  for (const Contact& c : w.contacts()) {
    const bool crate_on_floor = (c.a.body == "crate" && c.b.body == "floor") ||
                                (c.a.body == "floor" && c.b.body == "crate");
    ASSERT_TRUE(crate_on_floor) << c.a.body << " / " << c.b.body;
    const ContactSide& floor = c.a.body == "floor" ? c.a : c.b;
    EXPECT_EQ(floor.kind, BodyKind::Fixture);
    EXPECT_EQ(floor.part, "top");
    EXPECT_FALSE(floor.finger);
    impulse += c.normal_impulse;
  }
  EXPECT_NEAR(impulse, 0.2 * 9.81 * w.time_step(), 0.05 * 0.2 * 9.81 * w.time_step());
}

TEST(WorldViews, SnapshotsHoldEveryObjectAndGripperAndFingerContactsAreMarked) {
  const SceneSpec scene = make_scene(Task::CookSteak, 1);
  World w = build_world(scene);
  w.step(10);
  const Snapshot s = w.snapshot();
  EXPECT_DOUBLE_EQ(s.t, w.time());
  ASSERT_EQ(s.objects.size(), scene.objects.size());
  for (std::size_t i = 0; i < s.objects.size(); ++i)
    EXPECT_EQ(s.objects[i].name, scene.objects[i].name);
  ASSERT_EQ(s.grippers.size(), 2u);
  for (const auto& g : s.grippers) {
    EXPECT_EQ(g.finger_links.size(), 2u);
    EXPECT_NEAR(g.width, w.gripper(g.robot).width, 1e-12);
    EXPECT_LT((g.tcp.position - w.tcp_pose(g.robot).position).norm(), 1e-12);
  }
}

TEST(WorldViews, AGraspedCubeTouchesTheFingersByName) {
  World w = build_world(make_scene(Task::Stack, 1));
  const testing::JointPd pd = testing::JointPd::panda();
  const Pose cube = w.object_pose("red_cube");
  const Quat down = testing::down(std::remainder(cube.yaw(), kPi / 2));
  testing::move_tcp(w, "panda", Pose{cube.position + Vec3(0, 0, 0.1), down}, 1.2, pd, 0.1);
  testing::move_tcp(w, "panda", Pose{cube.position, down}, 0.8, pd, 0.2);
  w.set_gripper("panda", {0.0, 40.0});
  testing::hold_arms(w, {"panda"}, 0.6, pd);
  std::set<std::string> fingers;
  for (const Contact& c : w.contacts())
    for (const auto& [r, o] : {std::pair{c.a, c.b}, std::pair{c.b, c.a}})
      if (r.kind == BodyKind::Robot && o.body == "red_cube" && o.kind == BodyKind::Object) {
        EXPECT_TRUE(r.finger) << r.part;
        fingers.insert(r.part);
      }
  EXPECT_EQ(fingers, (std::set<std::string>{"panda_leftfinger", "panda_rightfinger"}));
}

TEST(WorldArms, HoldOnRequestKeepsThePostureUntilATorqueCommand) {
  World w = build_world(make_scene(Task::Stack, 1));
  const std::vector<double> q0 = w.joint_state("panda").position;
  w.hold("panda");
  EXPECT_EQ(w.control_mode("panda"), ControlMode::Hold);
  w.step(1000);
  const std::vector<double> q1 = w.joint_state("panda").position;
  for (std::size_t k = 0; k < q0.size(); ++k) EXPECT_NEAR(q1[k], q0[k], 2e-3) << k;
  const std::vector<double> g = w.gravity_torques("panda");
  EXPECT_TRUE(w.set_joint_torques("panda", g).accepted);
  EXPECT_EQ(w.control_mode("panda"), ControlMode::Torque);
}

TEST(WorldArms, APushMovesTheHandAndBadPushesAreRefused) {
  World w = build_world(make_scene(Task::Stack, 1));
  EXPECT_THAT(error_of([&] { w.set_external_force("panda", "panda_paw", Vec3(1, 0, 0)); }),
              HasSubstr("has no link 'panda_paw'"));
  EXPECT_THAT(error_of([&] { w.set_external_force("panda", "panda_hand", Vec3(kNan, 0, 0)); }),
              HasSubstr("is not finite"));
  EXPECT_THAT(error_of([&] { w.set_external_force("robot", "panda_hand", Vec3(1, 0, 0)); }),
              HasSubstr("robots: panda"));
  const Vec3 p0 = w.tcp_pose("panda").position;
  w.set_external_force("panda", "panda_hand", Vec3(0, 20, 0));
  for (int i = 0; i < 200; ++i) {
    w.set_joint_torques("panda", w.gravity_torques("panda"));
    w.step();
  }
  EXPECT_GT(w.tcp_pose("panda").position.y() - p0.y(), 0.01);
}

TEST(WorldArms, PlacingTheArmClampsToTheLimitsAndChecksTheInput) {
  World w = build_world(make_scene(Task::Stack, 1));
  std::vector<double> q = w.joint_state("panda").position;
  q[0] = 10.0;  // beyond the first joint's 2.9 rad
  w.set_joint_positions("panda", q);
  const RobotDescription& d = w.robot_spec("panda").description;
  EXPECT_NEAR(w.joint_state("panda").position[0],
              d.joints[d.joint_index("panda_joint1")].limits.upper, 1e-9);
  const std::vector<double> two{0.0, 0.0};
  EXPECT_THAT(error_of([&] { w.set_joint_positions("panda", two); }),
              HasSubstr("2 joint positions given, the arm has 7"));
  q[1] = kNan;
  EXPECT_THAT(error_of([&] { w.set_joint_positions("panda", q); }), HasSubstr("not finite"));
}

}  // namespace
}  // namespace narrate::sim
