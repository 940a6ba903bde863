// The EpisodeMonitor: the task's judge and the contact monitor composed into one verdict (Co
// apart from the criteria, targets less what the query keeps), the thresholds in one place, and
// real episodes in the physics world (a stack, a collision provoked by sweeping the arm through a
// cube, a pick and place).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <numbers>

#include "helpers.hpp"
#include "judge_helpers.hpp"
#include "narrate/core/error.hpp"
#include "narrate/sim/checkers.hpp"

namespace narrate::sim {
namespace {

using namespace testing;  // the judges' test helpers (judge_helpers.hpp)
using ::testing::HasSubstr;
constexpr double kE = testing::kEdge;
constexpr double kPi = std::numbers::pi;

TEST(Thresholds, PrintEveryValueInOnePlace) {
  const Thresholds t;
  const std::string text = t.to_string();
  for (const auto& [name, value] : t.entries()) EXPECT_THAT(text, HasSubstr(name + " = ")) << name;
  EXPECT_THAT(text, HasSubstr("column_xy = 0.5"));
  EXPECT_THAT(text, HasSubstr("drip_time = 0.25"));
  EXPECT_THAT(text, HasSubstr("burner_tilt_deg = 10"));
  EXPECT_THAT(text, HasSubstr("clean_reversal_turn_deg = 120"));
  EXPECT_GE(t.entries().size(), 30u);
}

// The shipped Stack scene with the column built on the blue cube (scene poses otherwise).
std::vector<std::pair<std::string, Pose>> stacked(const SceneSpec& scene) {
  const Vec3 b = scene.object("blue_cube")->pose.position;
  return {{"red_cube", at(b.x(), b.y(), 1.5 * kE)},
          {"green_cube", at(b.x(), b.y(), 2.5 * kE)},
          {"orange_cube", at(b.x(), b.y(), 3.5 * kE)}};
}

TEST(EpisodeMonitor, ACollisionFlagsCoButLeavesTheCriteriaMet) {
  const SceneSpec scene = make_scene(Task::Stack, 1);
  EpisodeMonitor m(scene, parse_query(Task::Stack, scene.query));
  m.observe(snap(scene, 0.0, {}, {}));
  for (int i = 1; i <= 50; ++i)  // the hand presses on the base cube for 50 ms
    m.observe(snap(scene, i * 1e-3, stacked(scene),
                   {touch(robot_side("panda", "panda_hand", false),
                          testing::object_side("blue_cube"), 0.002)}));
  m.observe(snap(scene, 2.0, stacked(scene), {}));
  const Verdict v = m.verdict();
  EXPECT_TRUE(v.collision);
  EXPECT_FALSE(v.planning) << reasons(v);
  EXPECT_FALSE(v.success);
  // The judge's measures first, then the monitor's.
  ASSERT_GE(v.measures.size(), 2u);
  EXPECT_EQ(v.measures[v.measures.size() - 2].name, "most displaced non-target (m)");
  EXPECT_EQ(v.measures.back().name, "collision events");
  EpisodeMonitor clean(scene, parse_query(Task::Stack, scene.query));
  clean.observe(snap(scene, 0.0, {}, {}));
  clean.observe(snap(scene, 2.0, stacked(scene), {}));
  EXPECT_TRUE(clean.verdict().success) << reasons(clean.verdict());
}

TEST(EpisodeMonitor, WhatTheQueryKeepsIsNoTargetAndCountsAsKnocked) {
  const SceneSpec scene = make_scene(Task::Pyramid, 1);
  const TaskQuery q = parse_query(
      Task::Pyramid,
      "build a pyramid with red and blue cube at the base, keep the blue cube at its original "
      "position");
  EpisodeMonitor m(scene, q);
  EXPECT_THAT(m.targets(), ::testing::ElementsAre("red_cube", "green_cube", "orange_cube"));
  Pose blue = scene.object("blue_cube")->pose;
  m.observe(snap(scene, 0.0, {}, {}));
  blue.position.x() += 0.03;
  m.observe(snap(scene, 1.0, {{"blue_cube", blue}}, {}));
  const Verdict v = m.verdict();
  EXPECT_TRUE(v.collision);
  EXPECT_THAT(v.collisions[0], HasSubstr("blue_cube was knocked"));
  EXPECT_THAT(reasons(v), HasSubstr("blue_cube moved"));
}

TEST(EpisodeMonitor, NothingObservedIsAPlanningFailure) {
  const EpisodeMonitor m(make_scene(Task::Clean, 1), TaskQuery{});
  const Verdict v = m.verdict();
  EXPECT_FALSE(v.success);
  EXPECT_TRUE(v.planning);
  EXPECT_THAT(reasons(v), HasSubstr("nothing was observed"));
}

TEST(EpisodeMonitor, KeepingAnObjectTheSceneLacksIsBadInput) {
  TaskQuery q;
  q.keep = {"steak"};
  try {
    EpisodeMonitor m(make_scene(Task::Clean, 1), q);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("keeps 'steak'"));
    EXPECT_THAT(e.what(), HasSubstr("sponge"));
  }
}

TEST(EpisodeMonitor, EveryTaskGetsItsJudgeAndTheContactMonitor) {
  for (const std::string& name : task_names()) {
    const SceneSpec scene = make_scene(parse_task(name), 1);
    EpisodeMonitor m(scene, parse_query(scene.task, scene.query));
    m.observe(snap(scene, 0.0, {}, {}));
    const Verdict v = m.verdict();
    EXPECT_EQ(v.task, scene.task);
    EXPECT_TRUE(v.planning) << name << ": the scene as it starts meets no task";
    EXPECT_FALSE(v.collision) << name;
    EXPECT_NE(measure(v, "collision events"), nullptr) << name;
    EXPECT_FALSE(m.targets().empty()) << name;
  }
}

TEST(StaticCheck, TakesTheCubesFromTheScene) {
  const SceneSpec scene =
      testing::with_cube_renamed(make_scene(Task::Stack, 1), "orange_cube", "yellow_cube");
  const StaticState st{{{"blue_cube", at(0, 0, kE / 2)},
                        {"red_cube", at(0, 0, 1.5 * kE)},
                        {"green_cube", at(0, 0, 2.5 * kE)},
                        {"yellow_cube", at(0, 0, 3.5 * kE)}},
                       {}};
  EXPECT_TRUE(check_static(scene, TaskQuery{}, st).success);
  // The shipped scene has an orange cube, not a yellow one.
  EXPECT_THROW(check_static(Task::Stack, TaskQuery{}, st), InputError);
  EXPECT_THROW(check_static(make_scene(Task::Clean, 1), TaskQuery{}, st), InputError);
}

// ---- episodes in the physics world ----------------------------------------------------------

// Observes `steps` physics steps.
void run(World& w, EpisodeMonitor& m, const std::vector<std::string>& robots, double seconds) {
  const testing::JointPd pd = testing::JointPd::panda();
  testing::hold_arms(w, robots, seconds, pd, [&] { m.observe(w.snapshot()); });
}

TEST(WorldEpisode, APlacedStackSettlesAndSucceeds) {
  const SceneSpec scene = make_scene(Task::Stack, 8);
  World w = build_world(scene);
  EpisodeMonitor m(scene, parse_query(Task::Stack, scene.query));
  m.observe(w.snapshot());
  const Vec3 b = w.object_pose("blue_cube").position;
  const double yaw = w.object_pose("blue_cube").yaw();
  int level = 1;
  for (const char* c : {"red_cube", "orange_cube", "green_cube"}) {
    w.set_object_pose(
        c, at(b.x() + 0.002 * level, b.y(), kE / 2 + level * kE + 1e-4, yaw + 0.1 * level));
    ++level;
  }
  run(w, m, {"panda"}, 1.5);
  const Verdict v = m.verdict();
  EXPECT_TRUE(v.success) << reasons(v);
  EXPECT_FALSE(v.collision);
  EXPECT_NEAR(w.object_pose("green_cube").position.z(), 3.5 * kE, 2e-3);
}

TEST(WorldEpisode, AnArmSweptThroughTheBaseCubeIsACollision) {
  const SceneSpec scene = make_scene(Task::Stack, 8);
  World w = build_world(scene);
  EpisodeMonitor m(scene, parse_query(Task::Stack, scene.query));
  const testing::JointPd pd = testing::JointPd::panda();
  auto observe = [&] { m.observe(w.snapshot()); };
  observe();
  const Vec3 c = w.object_pose("blue_cube").position;
  testing::move_tcp(w, "panda", Pose{c + Vec3(-0.1, 0, 0.1), testing::down(kPi / 2)}, 1.2, pd, 0.1,
                    observe);
  testing::move_tcp(w, "panda", Pose{c + Vec3(-0.1, 0, 0.02), testing::down(kPi / 2)}, 0.6, pd, 0.1,
                    observe);
  // A straight sweep at cube height, fingers in line with it (an open gripper sideways would let
  // the cube pass between its fingers).
  for (int k = 1; k <= 11; ++k)
    testing::move_tcp(w, "panda", Pose{c + Vec3(-0.1 + 0.02 * k, 0, 0.02), testing::down(kPi / 2)},
                      0.15, pd, 0.0, observe);
  testing::hold_arms(w, {"panda"}, 0.5, pd, observe);
  const Verdict v = m.verdict();
  EXPECT_TRUE(v.collision);
  EXPECT_FALSE(v.success);
  ASSERT_FALSE(v.collisions.empty());
  std::string all;
  for (const auto& s : v.collisions) all += s + "\n";
  EXPECT_THAT(all, HasSubstr("blue_cube was knocked"));
  EXPECT_THAT(all, HasSubstr("panda/"));
  EXPECT_GT(measure(v, "collision events")->value, 0.0);
}

TEST(WorldEpisode, MovingThroughFreeSpaceIsNoCollision) {
  const SceneSpec scene = make_scene(Task::Stack, 8);
  World w = build_world(scene);
  EpisodeMonitor m(scene, parse_query(Task::Stack, scene.query));
  const testing::JointPd pd = testing::JointPd::panda();
  auto observe = [&] { m.observe(w.snapshot()); };
  observe();
  const Vec3 c = w.object_pose("blue_cube").position;
  testing::move_tcp(w, "panda", Pose{c + Vec3(-0.1, 0, 0.15), testing::down(0.0)}, 1.0, pd, 0.2,
                    observe);
  testing::move_tcp(w, "panda", Pose{c + Vec3(0.12, 0, 0.15), testing::down(0.0)}, 0.8, pd, 0.5,
                    observe);
  const Verdict v = m.verdict();
  EXPECT_FALSE(v.collision) << (v.collisions.empty() ? "" : v.collisions[0]);
  EXPECT_TRUE(v.planning);  // nothing was stacked
}

TEST(WorldEpisode, PickingAndPlacingACubeIsNoCollision) {
  const SceneSpec scene = make_scene(Task::Stack, 8);
  World w = build_world(scene);
  EpisodeMonitor m(scene, parse_query(Task::Stack, scene.query));
  const testing::JointPd pd = testing::JointPd::panda();
  auto observe = [&] { m.observe(w.snapshot()); };
  observe();
  const Pose red = w.object_pose("red_cube"), blue = w.object_pose("blue_cube");
  const double yaw = std::remainder(red.yaw(), kPi / 2),
               place_yaw = std::remainder(blue.yaw(), kPi / 2);
  testing::move_tcp(w, "panda", Pose{red.position + Vec3(0, 0, 0.1), testing::down(yaw)}, 1.2, pd,
                    0.1, observe);
  testing::move_tcp(w, "panda", Pose{red.position, testing::down(yaw)}, 0.8, pd, 0.2, observe);
  w.set_gripper("panda", {0.0, 40.0});
  testing::hold_arms(w, {"panda"}, 0.6, pd, observe);
  testing::move_tcp(w, "panda", Pose{red.position + Vec3(0, 0, 0.12), testing::down(yaw)}, 0.8, pd,
                    0.1, observe);
  testing::move_tcp(w, "panda", Pose{blue.position + Vec3(0, 0, 0.12), testing::down(place_yaw)},
                    1.2, pd, 0.1, observe);
  testing::move_tcp(w, "panda",
                    Pose{blue.position + Vec3(0, 0, kE + 0.002), testing::down(place_yaw)}, 0.8, pd,
                    0.3, observe);
  w.set_gripper("panda", {0.08, 40.0});
  testing::hold_arms(w, {"panda"}, 0.6, pd, observe);
  testing::move_tcp(w, "panda", Pose{blue.position + Vec3(0, 0, 0.15), testing::down(place_yaw)},
                    0.8, pd, 0.5, observe);
  const Verdict v = m.verdict();
  EXPECT_FALSE(v.collision) << (v.collisions.empty() ? "" : v.collisions[0]);
  EXPECT_TRUE(measure(v, "red_cube over blue_cube: xy offset")->ok);
  EXPECT_TRUE(measure(v, "red_cube over blue_cube: height step")->ok);
  EXPECT_FALSE(v.success);  // two cubes are still on the table
}

}  // namespace
}  // namespace narrate::sim
