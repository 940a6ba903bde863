// Keep-out spheres (narrate/dialect/keep_out.hpp): the collision-style inequalities that are
// exactly ||x - p|| >= r are recognised with their centre and radius at the scene's values;
// every other inequality is left out.

#include <gtest/gtest.h>

#include "helpers.hpp"
#include "narrate/dialect/keep_out.hpp"

namespace narrate::dialect {
namespace {

// The spheres of an answer whose inequalities are `ineqs`, at `scene`.
std::vector<KeepOutSphere> spheres(const std::vector<std::string>& ineqs,
                                   const SceneState& scene = testing::cube_scene()) {
  OdAnswer a;
  a.objective = "ca.sumsqr(x - red_cube.position)";
  a.inequality_constraints = ineqs;
  if (scene.arms.size() == 2) a.objective = "ca.sumsqr(x_left - x_right)";
  KeepOutShapes shapes(compile(a, Environment::from_scene(scene)));
  return shapes.at(scene);
}

TEST(KeepOut, ANormBoundIsASphereAtThePointWithItsRadius) {
  const SceneState scene = testing::cube_scene();
  const auto s =
      spheres({"x[2] - 0.5", "1.5 * blue_cube.size - ca.norm_2(x - blue_cube.position)"});
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].field, "inequality_constraints[1]");
  EXPECT_EQ(s[0].arm, "");
  EXPECT_NEAR((s[0].centre - scene.object("blue_cube")->position).norm(), 0.0, 1e-15);
  EXPECT_NEAR(s[0].radius, 1.5 * 0.04, 1e-15);
}

TEST(KeepOut, SquaredDistancesScaledNormsAndShiftedCentresAreSpheresToo) {
  const SceneState scene = testing::cube_scene();
  const auto s = spheres({"0.0025 - ca.sumsqr(x - green_cube.position)",
                          "0.1 - ca.norm_2(2 * (x - (x0 + np.array([0, 0, 0.1]))))",
                          "red_cube.size - np.linalg.norm(red_cube.position - x)",
                          "0.04 - ca.sqrt(ca.sumsqr(x - blue_cube.position) ** 2)"});
  ASSERT_EQ(s.size(), 4u);
  EXPECT_NEAR((s[0].centre - scene.object("green_cube")->position).norm(), 0.0, 1e-15);
  EXPECT_NEAR(s[0].radius, 0.05, 1e-15);
  EXPECT_NEAR((s[1].centre - (scene.arms[0].x0 + Vec3(0, 0, 0.1))).norm(), 0.0, 1e-15);
  EXPECT_NEAR(s[1].radius, 0.05, 1e-15);
  EXPECT_NEAR((s[2].centre - scene.object("red_cube")->position).norm(), 0.0, 1e-15);
  EXPECT_NEAR(s[2].radius, 0.04, 1e-15);
  EXPECT_NEAR(s[3].radius, 0.2, 1e-15) << "sqrt(|x - p|^4) = |x - p|^2 >= 0.04";
}

TEST(KeepOut, WhatIsNotExactlyASphereIsLeftOut) {
  for (const char* ineq : {
           "0.05 - ca.norm_2(x[:2] - blue_cube.position[:2])",  // a cylinder
           "0.05 - ca.norm_1(x - blue_cube.position)",          // an octahedron
           "0.05 - ca.norm_inf(x - blue_cube.position)",        // a cube
           "ca.norm_2(x - blue_cube.position) - 0.05",          // keep within
           "0.05 - ca.norm_2(x - blue_cube.position) - 0.1 * x[2]",
           "0.05 - ca.norm_2(ca.vertcat(x[0], 2 * x[1], x[2]) - red_cube.position)",  // ellipsoid
           "0.05 - ca.norm_2(x - blue_cube.position + dx)",  // a velocity in it
           "0.05 - ca.norm_2(x - blue_cube.position) * ca.cos(x[0])",
           "x[2] - 0.3",
       }) {
    SCOPED_TRACE(ineq);
    EXPECT_TRUE(spheres({ineq}).empty());
  }
}

TEST(KeepOut, ADistanceBetweenTwoArmsIsNoSphereAndEachArmsOwnIs) {
  const SceneState scene = testing::steak_scene();
  const auto s = spheres(
      {"0.1 - ca.norm_2(x_left - x_right)", "pan.size - ca.norm_2(x_right - pan.position)"}, scene);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].arm, "right");
  EXPECT_EQ(s[0].field, "inequality_constraints[1]");
  EXPECT_NEAR((s[0].centre - scene.object("pan")->position).norm(), 0.0, 1e-15);
}

TEST(KeepOut, ARadiusThatIsNotPositiveThereDrawsNothing) {
  EXPECT_TRUE(spheres({"blue_cube.position[2] - 0.5 - ca.norm_2(x - blue_cube.position)",
                       "-0.01 - ca.sumsqr(x - blue_cube.position)"})
                  .empty());
}

TEST(KeepOut, TheSpheresFollowTheScene) {
  OdAnswer a;
  a.objective = "ca.sumsqr(x - red_cube.position)";
  a.inequality_constraints = {"1.5 * blue_cube.size - ca.norm_2(x - blue_cube.position)"};
  SceneState scene = testing::cube_scene();
  KeepOutShapes shapes(compile(a, Environment::from_scene(scene)));
  EXPECT_EQ(shapes.size(), 1u);
  scene.objects[0].position = {0.1, 0.2, 0.3};
  scene.objects[0].size = 0.1;
  const auto s = shapes.at(scene);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_NEAR((s[0].centre - Vec3(0.1, 0.2, 0.3)).norm(), 0.0, 1e-15);
  EXPECT_NEAR(s[0].radius, 0.15, 1e-15);
  scene.objects.erase(scene.objects.begin());
  EXPECT_TRUE(shapes.at(scene).empty()) << "the scene lacks blue_cube";
}

}  // namespace
}  // namespace narrate::dialect
