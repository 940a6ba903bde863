// The Pyramid judge: the query's two base cubes side by side on the table, a third on both, the
// cubes the query keeps where they were.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "judge_helpers.hpp"
#include "narrate/core/error.hpp"

namespace narrate::sim {
namespace {

using namespace testing;  // the judges' test helpers (judge_helpers.hpp)
using ::testing::HasSubstr;

constexpr double kE = kEdge;

TEST(PyramidJudge, TwoAdjacentBasesAndATopSucceed) {
  const auto st = cubes(at(0.0, 0.0, kE / 2), at(0.0, 0.042, kE / 2, 0.2),
                        at(0.002, 0.021, 1.5 * kE), at(0.2, 0.2, kE / 2));
  const Verdict v =
      check_static(Task::Pyramid, parse_query(Task::Pyramid, default_query(Task::Pyramid)), st);
  EXPECT_TRUE(v.success) << reasons(v);
  ASSERT_NE(measure(v, "(top)"), nullptr);
  EXPECT_THAT(measure(v, "(top)")->name, HasSubstr("green_cube"));
}

TEST(PyramidJudge, ApartBasesOrAnOffTopOrTheWrongBaseFail) {
  const TaskQuery q = parse_query(Task::Pyramid, default_query(Task::Pyramid));
  const auto apart =
      cubes(at(0, 0, kE / 2), at(0, 0.09, kE / 2), at(0, 0.045, 1.5 * kE), at(0.2, 0.2, kE / 2));
  const Verdict v = check_static(Task::Pyramid, q, apart);
  EXPECT_FALSE(v.success);
  EXPECT_THAT(reasons(v), HasSubstr("not adjacent"));
  const auto off = cubes(at(0, 0, kE / 2), at(0, 0.042, kE / 2), at(0.03, 0.021, 1.5 * kE),
                         at(0.2, 0.2, kE / 2));
  EXPECT_FALSE(check_static(Task::Pyramid, q, off).success);
  // Green and orange form the pyramid, red and blue were asked for.
  const auto other =
      cubes(at(0.2, 0.2, kE / 2), at(0.3, 0.3, kE / 2), at(0, 0, kE / 2), at(0, 0.042, kE / 2));
  EXPECT_FALSE(check_static(Task::Pyramid, q, other).success);
}

TEST(PyramidJudge, KeepAtTheOriginalPositionIsEnforced) {
  const TaskQuery q = parse_query(Task::Pyramid,
                                  "build a pyramid with red and blue cube at the base and keep the "
                                  "blue cube at its original position");
  ASSERT_EQ(q.keep, std::vector<std::string>{"blue_cube"});
  StaticState st = cubes(at(0, 0, kE / 2), at(0, 0.042, kE / 2), at(0.001, 0.021, 1.5 * kE),
                         at(0.2, 0.2, kE / 2));
  EXPECT_THROW(check_static(Task::Pyramid, q, st), InputError);  // no initial poses
  st.initial = {{"blue_cube", at(0.004, 0.0, kE / 2)}};
  EXPECT_TRUE(check_static(Task::Pyramid, q, st).success);
  st.initial = {{"blue_cube", at(0.03, 0.0, kE / 2)}};
  const Verdict moved = check_static(Task::Pyramid, q, st);
  EXPECT_FALSE(moved.success);
  EXPECT_THAT(reasons(moved), HasSubstr("blue_cube moved"));
}

TEST(PyramidJudge, AnEpisodeKeepsTheCubeFromItsFirstSnapshot) {
  const SceneSpec scene = make_scene(Task::Pyramid, 2);
  const TaskQuery q =
      parse_query(Task::Pyramid,
                  "build a pyramid with red and blue cube at the base, keep the blue cube at "
                  "its original position");
  const Vec3 blue = scene.object("blue_cube")->pose.position;
  auto pyramid_at = [&](const Vec3& b) {
    return std::vector<std::pair<std::string, Pose>>{
        {"blue_cube", at(b.x(), b.y(), kE / 2)},
        {"red_cube", at(b.x(), b.y() + 0.042, kE / 2)},
        {"green_cube", at(b.x(), b.y() + 0.021, 1.5 * kE)}};
  };
  auto run = [&](const Vec3& blue_end) {
    testing::JudgeRun run(scene, q);
    run.observe(testing::snap(scene, 0.0, {}, {}));
    run.observe(testing::snap(scene, 9.0, pyramid_at(blue_end), {}));
    return run.verdict();
  };
  const Verdict kept = run(blue);
  EXPECT_TRUE(kept.success) << reasons(kept);
  const Verdict moved = run(blue + Vec3(0.03, 0, 0));
  EXPECT_FALSE(moved.success);
  EXPECT_THAT(reasons(moved), HasSubstr("blue_cube moved"));
}

TEST(PyramidJudge, OtherColoursFromTheSceneWork) {
  // The red cube is a yellow one in this scene.
  const SceneSpec scene =
      testing::with_cube_renamed(make_scene(Task::Pyramid, 1), "red_cube", "yellow_cube");
  TaskQuery q;
  q.pyramid_base = {"yellow_cube", "green_cube"};
  const Verdict v = testing::judge_once(scene, q,
                                        testing::snap(scene, 5.0,
                                                      {{"yellow_cube", at(0.1, 0.0, kE / 2)},
                                                       {"green_cube", at(0.1, 0.042, kE / 2)},
                                                       {"orange_cube", at(0.1, 0.021, 1.5 * kE)}},
                                                      {}));
  EXPECT_TRUE(v.success) << reasons(v);
  EXPECT_THAT(measure(v, "(top)")->name, HasSubstr("orange_cube"));
}

TEST(PyramidJudge, BasesTheSceneCannotGiveAreBadInput) {
  const SceneSpec scene = make_scene(Task::Pyramid, 1);
  TaskQuery q;
  q.pyramid_base = {"red_cube"};
  EXPECT_THAT(testing::judge_error(scene, q), HasSubstr("exactly two base cubes"));
  q.pyramid_base = {"red_cube", "red_cube"};
  EXPECT_THAT(testing::judge_error(scene, q), HasSubstr("both red_cube"));
  q.pyramid_base = {"red_cube", "yellow_cube"};
  const std::string error = testing::judge_error(scene, q);
  EXPECT_THAT(error, HasSubstr("yellow_cube"));
  EXPECT_THAT(error, HasSubstr("cubes: blue_cube, red_cube, green_cube, orange_cube"));
  // Two cubes make no pyramid.
  const SceneSpec two = testing::without(testing::without(scene, "green_cube"), "orange_cube");
  EXPECT_THAT(testing::judge_error(two), HasSubstr("three cubes, the scene has 2"));
}

}  // namespace
}  // namespace narrate::sim
