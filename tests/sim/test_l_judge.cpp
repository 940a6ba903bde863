// The L judge: four cubes flat on the table, three in a line and the fourth at a right angle
// beside an end.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>
#include <numbers>

#include "judge_helpers.hpp"
#include "narrate/core/error.hpp"

namespace narrate::sim {
namespace {

using namespace testing;  // the judges' test helpers (judge_helpers.hpp)
using ::testing::HasSubstr;

constexpr double kE = kEdge;
constexpr double kPi = std::numbers::pi;

// Cube centres (xy) of an L: a line a-m-b and a foot at the end `a`, turned `corner_deg`.
std::vector<Eigen::Vector2d> l_points(double yaw, double corner_deg, double bend_deg = 0.0) {
  const double s = 0.045;
  const Eigen::Rotation2Dd R(yaw);
  const Eigen::Vector2d a(0, 0), m = R * Eigen::Vector2d(s, 0);
  const Eigen::Vector2d b =
      m + R * Eigen::Rotation2Dd(bend_deg * kPi / 180) * Eigen::Vector2d(s, 0);
  const Eigen::Vector2d f =
      a + R * Eigen::Rotation2Dd(corner_deg * kPi / 180) * Eigen::Vector2d(s, 0);
  return {a, m, b, f};
}

Pose on_table(const Eigen::Vector2d& v) { return at(v.x() + 0.1, v.y() - 0.05, kE / 2); }

StaticState l_shape(double yaw, double corner_deg, double bend_deg = 0.0) {
  const auto p = l_points(yaw, corner_deg, bend_deg);
  return cubes(on_table(p[0]), on_table(p[1]), on_table(p[2]), on_table(p[3]));
}

TEST(LJudge, AnLInAnyOrientationSucceeds) {
  for (double yaw : {0.0, 0.6, -2.0})
    for (double corner : {90.0, -90.0, 80.0}) {
      const Verdict v = check_static(Task::L, TaskQuery{}, l_shape(yaw, corner));
      EXPECT_TRUE(v.success) << "yaw " << yaw << " corner " << corner << ": " << reasons(v);
    }
}

TEST(LJudge, WrongLsFail) {
  // A straight line of four, a foot at 60 degrees, a bent line, a square, a lifted cube.
  EXPECT_FALSE(check_static(Task::L, TaskQuery{}, l_shape(0.0, 180.0)).success);
  EXPECT_FALSE(check_static(Task::L, TaskQuery{}, l_shape(0.3, 60.0)).success);
  EXPECT_FALSE(check_static(Task::L, TaskQuery{}, l_shape(0.3, 90.0, 30.0)).success);
  const auto square =
      cubes(at(0, 0, kE / 2), at(0.045, 0, kE / 2), at(0, 0.045, kE / 2), at(0.045, 0.045, kE / 2));
  EXPECT_FALSE(check_static(Task::L, TaskQuery{}, square).success);
  StaticState lifted = l_shape(0.0, 90.0);
  lifted.objects[2].pose.position.z() += kE;
  const Verdict v = check_static(Task::L, TaskQuery{}, lifted);
  EXPECT_FALSE(v.success);
  EXPECT_THAT(reasons(v), HasSubstr("not flat on the table"));
}

TEST(LJudge, MissingCubesAndOtherTasksAreBadInput) {
  StaticState st = l_shape(0.0, 90.0);
  st.objects.pop_back();
  try {
    check_static(Task::L, TaskQuery{}, st);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("the state has no 'orange_cube'"));
  }
  st = l_shape(0.0, 90.0);
  st.objects[1].pose.position.x() = std::numeric_limits<double>::infinity();
  EXPECT_THROW(check_static(Task::L, TaskQuery{}, st), InputError);
  EXPECT_THROW(check_static(Task::Clean, TaskQuery{}, l_shape(0.0, 90.0)), InputError);
}

TEST(LJudge, AnEpisodeOfCubesOfOtherColoursIsJudged) {
  const SceneSpec scene = testing::with_cube_renamed(
      testing::with_cube_renamed(make_scene(Task::L, 1), "green_cube", "yellow_cube"), "blue_cube",
      "purple_cube");
  const auto p = l_points(0.4, 90.0);
  const std::vector<std::string> names = cube_names(scene);
  ASSERT_EQ(names,
            (std::vector<std::string>{"purple_cube", "red_cube", "yellow_cube", "orange_cube"}));
  std::vector<std::pair<std::string, Pose>> placed;
  for (std::size_t i = 0; i < names.size(); ++i) placed.push_back({names[i], on_table(p[i])});
  const Verdict ok = testing::judge_once(scene, TaskQuery{}, testing::snap(scene, 9.0, placed, {}));
  EXPECT_TRUE(ok.success) << reasons(ok);
  placed[3].second.position.z() += kE;  // the foot on top of the line's end
  const Verdict lifted =
      testing::judge_once(scene, TaskQuery{}, testing::snap(scene, 9.0, placed, {}));
  EXPECT_FALSE(lifted.success);
  EXPECT_THAT(reasons(lifted), HasSubstr("orange_cube is not flat"));
}

TEST(LJudge, AnLNeedsFourCubes) {
  const SceneSpec five = testing::with_extra_cube(make_scene(Task::L, 1), "red_cube", "yellow_cube",
                                                  at(0.3, 0.3, kE / 2));
  EXPECT_THAT(testing::judge_error(five), HasSubstr("4 cubes, the scene has 5"));
  EXPECT_THAT(testing::judge_error(testing::without(make_scene(Task::L, 1), "red_cube")),
              HasSubstr("4 cubes, the scene has 3"));
}

}  // namespace
}  // namespace narrate::sim
