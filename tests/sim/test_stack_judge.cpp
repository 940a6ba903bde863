// The Stack judge: every cube of the scene in one column on the query's base, at rest, released.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "judge_helpers.hpp"
#include "narrate/core/error.hpp"

namespace narrate::sim {
namespace {

using namespace testing;  // the judges' test helpers (judge_helpers.hpp)
using ::testing::HasSubstr;

constexpr double kE = kEdge;

TEST(StackJudge, ACorrectColumnOnTheNamedBaseSucceeds) {
  const auto st = cubes(at(0.0, 0.0, kE / 2), at(0.003, -0.002, 1.5 * kE, 0.3),
                        at(-0.004, 0.001, 2.5 * kE), at(0.002, 0.004, 3.5 * kE, 0.7));
  const Verdict v =
      check_static(Task::Stack, parse_query(Task::Stack, default_query(Task::Stack)), st);
  EXPECT_TRUE(v.success) << reasons(v);
  EXPECT_FALSE(v.planning);
  ASSERT_NE(measure(v, "red_cube over blue_cube: xy offset"), nullptr);
  EXPECT_NEAR(measure(v, "red_cube over blue_cube: height step")->value, kE, 1e-12);
}

TEST(StackJudge, AnOffsetCubeFails) {
  const auto st = cubes(at(0.0, 0.0, kE / 2), at(0.003, 0.0, 1.5 * kE),
                        at(0.003 + 0.025, 0.0, 2.5 * kE), at(0.02, 0.0, 3.5 * kE));
  const Verdict v = check_static(Task::Stack, TaskQuery{}, st);
  EXPECT_FALSE(v.success);
  EXPECT_TRUE(v.planning);
  EXPECT_THAT(reasons(v), HasSubstr("green_cube"));
  ASSERT_NE(measure(v, "green_cube over red_cube: xy offset"), nullptr);
  EXPECT_FALSE(measure(v, "green_cube over red_cube: xy offset")->ok);
}

TEST(StackJudge, TheWrongBaseOrAGapFails) {
  // A perfect column, but on red while the query says blue.
  const auto on_red =
      cubes(at(0, 0, 1.5 * kE), at(0, 0, kE / 2), at(0, 0, 2.5 * kE), at(0, 0, 3.5 * kE));
  const Verdict wrong = check_static(Task::Stack, TaskQuery{}, on_red);
  EXPECT_FALSE(wrong.success);
  EXPECT_THAT(reasons(wrong), HasSubstr("red_cube is below the base blue_cube"));
  TaskQuery red;
  red.stack_base = "red_cube";
  EXPECT_TRUE(check_static(Task::Stack, red, on_red).success);
  // A cube hovering 1.5 edges above the one below.
  const auto gap =
      cubes(at(0, 0, kE / 2), at(0, 0, 1.5 * kE), at(0, 0, 2.5 * kE), at(0, 0, 4.0 * kE));
  EXPECT_FALSE(check_static(Task::Stack, TaskQuery{}, gap).success);
  // Cubes scattered on the table.
  const auto flat =
      cubes(at(0, 0, kE / 2), at(0.1, 0, kE / 2), at(0.2, 0, kE / 2), at(0.3, 0, kE / 2));
  EXPECT_FALSE(check_static(Task::Stack, TaskQuery{}, flat).success);
}

// The scene's cubes stacked on the blue one (scene order, one edge apart), as a snapshot.
std::vector<std::pair<std::string, Pose>> column(const SceneSpec& scene, const std::string& base) {
  const Vec3 b = scene.object(base)->pose.position;
  std::vector<std::pair<std::string, Pose>> out{{base, at(b.x(), b.y(), kE / 2)}};
  int level = 1;
  for (const auto& c : cube_names(scene))
    if (c != base) out.push_back({c, at(b.x(), b.y(), kE / 2 + kE * level++)});
  return out;
}

TEST(StackJudge, AnEpisodeEndsWithTheColumnAtRestAndReleased) {
  const SceneSpec scene = make_scene(Task::Stack, 1);
  const TaskQuery q = parse_query(Task::Stack, scene.query);
  const auto stacked = column(scene, "blue_cube");
  const Verdict ok = testing::judge_once(scene, q, testing::snap(scene, 5.0, stacked, {}));
  EXPECT_TRUE(ok.success) << reasons(ok);
  ASSERT_NE(measure(ok, "fastest cube speed"), nullptr);
  // Still moving.
  Snapshot moving = testing::snap(scene, 5.0, stacked, {});
  for (auto& o : moving.objects)
    if (o.name == "orange_cube") o.linear_velocity = Vec3(0.05, 0, 0);
  const Verdict v = testing::judge_once(scene, q, moving);
  EXPECT_FALSE(v.success);
  EXPECT_THAT(reasons(v), HasSubstr("not at rest"));
  // Still held by the gripper.
  const Verdict held = testing::judge_once(
      scene, q, testing::snap(scene, 5.0, stacked, testing::held_by("panda", "orange_cube")));
  EXPECT_FALSE(held.success);
  EXPECT_THAT(reasons(held), HasSubstr("not released"));
}

TEST(StackJudge, TheCubesComeFromTheSceneWhateverTheirColour) {
  // Five cubes, one of them yellow: the column needs all five, on the yellow one.
  const SceneSpec base_scene = make_scene(Task::Stack, 1);
  const SceneSpec scene =
      testing::with_extra_cube(base_scene, "red_cube", "yellow_cube", at(0.3, 0.3, kE / 2));
  ASSERT_EQ(cube_names(scene).size(), 5u);
  TaskQuery q;
  q.stack_base = "yellow_cube";
  const Verdict ok =
      testing::judge_once(scene, q, testing::snap(scene, 5.0, column(scene, "yellow_cube"), {}));
  EXPECT_TRUE(ok.success) << reasons(ok);
  EXPECT_EQ(testing::JudgeRun(scene, q).targets().size(), 4u);
  // The shipped four stacked on blue leave the yellow cube out of the column.
  q.stack_base = "blue_cube";
  const Verdict four =
      testing::judge_once(scene, q, testing::snap(scene, 5.0, column(base_scene, "blue_cube"), {}));
  EXPECT_FALSE(four.success);
  EXPECT_THAT(reasons(four), HasSubstr("yellow_cube"));
}

TEST(StackJudge, ABaseTheSceneLacksIsBadInput) {
  TaskQuery q;
  q.stack_base = "purple_cube";
  const std::string error = testing::judge_error(make_scene(Task::Stack, 1), q);
  EXPECT_THAT(error, HasSubstr("purple_cube"));
  EXPECT_THAT(error, HasSubstr("cubes: blue_cube, red_cube, green_cube, orange_cube"));
  EXPECT_THROW(
      check_static(Task::Stack, q, cubes(at(0, 0, 0), at(0, 0, 0), at(0, 0, 0), at(0, 0, 0))),
      InputError);
}

TEST(StackJudge, EveryCubeButTheBaseIsATarget) {
  const SceneSpec scene = make_scene(Task::Stack, 1);
  TaskQuery q;
  q.stack_base = "green_cube";
  EXPECT_THAT(testing::JudgeRun(scene, q).targets(),
              ::testing::ElementsAre("blue_cube", "red_cube", "orange_cube"));
}

}  // namespace
}  // namespace narrate::sim
