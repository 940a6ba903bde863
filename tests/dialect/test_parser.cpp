// The dialect accepts what DESIGN §5 and the paper write, with NumPy/Python semantics.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "helpers.hpp"

namespace narrate::dialect {
namespace {

using testing::cube_scene;
using testing::eval_expr;
using testing::eval_vector;
using testing::steak_scene;

MATCHER_P(NearVector, expected, "") {
  if (arg.size() != expected.size()) return false;
  for (std::size_t i = 0; i < arg.size(); ++i)
    if (std::fabs(arg[i] - expected[i]) > 1e-12) return false;
  return true;
}
std::vector<double> V(std::initializer_list<double> v) { return v; }

TEST(Dialect, DesignExampleCompiles) {
  OdAnswer a;
  a.objective = "ca.norm_2(x - (blue_cube.position + np.array([0, 0, blue_cube.size])))**2";
  a.inequality_constraints = {"red_cube.size - ca.norm_2(x - red_cube.position)"};
  const auto f = compile(a, Environment::from_scene(cube_scene()));
  EXPECT_EQ(f.scalar_inequalities(), 1u);
  EXPECT_EQ(f.inequalities[0].collision_arms, std::vector<std::string>{""});
  // x = (0.3, 0.1, 0.2), target = (0.5, 0, 0.06): 0.04 + 0.01 + 0.0196
  EXPECT_NEAR(testing::eval_node(f, f.objective, cube_scene()), 0.0696, 1e-12);
}

TEST(Dialect, PaperCookSteakExampleCompilesOnceFixed) {
  // The paper's answer with the typo repaired (the typo itself is tested in test_errors).
  OdAnswer a;
  a.objective =
      "ca.norm_2(x_left[:3]-(stove.x[:3]+[0, 0, 0.1]))**2 + "
      "ca.norm_2(x_right[:3]-(stove.x[:3]+[0, 0, 0.1]))**2";
  a.equality_constraints = {
      "ca.norm_2(x0_left[:3] - x0_right[:3]) - ca.norm_2(x_left[:3] - x_right[:3])"};
  const auto f = compile(a, Environment::from_scene(steak_scene()));
  EXPECT_EQ(f.scalar_equalities(), 1u);
  EXPECT_EQ(f.arms, (std::vector<std::string>{"left", "right"}));
  EXPECT_NEAR(testing::eval_node(f, f.equalities[0].elements[0], steak_scene()), 0.0, 1e-15);
}

TEST(Dialect, PaperStackConstraintsCompile) {
  OdAnswer a;
  a.objective = "ca.norm_2(x[:3] - (blue_cube.x[:3] + [0, 0, blue_cube.size]))**2";
  a.inequality_constraints = {"blue_cube.size/2 - ca.norm_2(x[:3] - red_cube.x[:3])",
                              "blue_cube.size/2 - ca.norm_2(x[:3] - green_cube.x[:3])"};
  EXPECT_NO_THROW(compile(a, Environment::from_scene(cube_scene())));
}

TEST(Dialect, PythonPrecedence) {
  EXPECT_DOUBLE_EQ(eval_expr("-2**2"), -4.0);
  EXPECT_DOUBLE_EQ(eval_expr("2**3**2"), 512.0);
  EXPECT_DOUBLE_EQ(eval_expr("2**-1"), 0.5);
  EXPECT_DOUBLE_EQ(eval_expr("1 + 2 * 3 - 4 / 2"), 5.0);
  EXPECT_DOUBLE_EQ(eval_expr("(1 + 2) * 3"), 9.0);
  EXPECT_DOUBLE_EQ(eval_expr("-(1 - 3)"), 2.0);
  EXPECT_DOUBLE_EQ(eval_expr("--1"), 1.0);
  EXPECT_DOUBLE_EQ(eval_expr("+1"), 1.0);
  EXPECT_DOUBLE_EQ(eval_expr("1e-3 * 1000"), 1.0);
  EXPECT_DOUBLE_EQ(eval_expr(".5 + 1."), 1.5);
  EXPECT_DOUBLE_EQ(eval_expr("1 < 2"), 1.0);
  EXPECT_DOUBLE_EQ(eval_expr("1 + 1 == 2"), 1.0);
  EXPECT_DOUBLE_EQ(eval_expr("3 <= 2"), 0.0);
}

TEST(Dialect, NamesAndAliases) {
  const SceneState s = cube_scene();
  EXPECT_DOUBLE_EQ(eval_expr("x[0] + x[1] + x[2]"), 0.3 + 0.1 + 0.2);
  EXPECT_DOUBLE_EQ(eval_expr("psi"), 0.1);
  EXPECT_DOUBLE_EQ(eval_expr("dx[2]"), 0.03);
  EXPECT_DOUBLE_EQ(eval_expr("x0[2]"), 0.3);
  EXPECT_DOUBLE_EQ(eval_expr("t"), 1.5);
  EXPECT_DOUBLE_EQ(eval_expr("blue_cube.size"), 0.04);
  EXPECT_DOUBLE_EQ(eval_expr("blue_cube.psi"), 0.2);
  EXPECT_THAT(eval_vector("blue_cube.x - blue_cube.position"), NearVector(V({0, 0, 0})));
  EXPECT_THAT(eval_vector("x[:3] - x"), NearVector(V({0, 0, 0})));
  EXPECT_DOUBLE_EQ(eval_expr("np.pi"), std::numbers::pi);
  EXPECT_DOUBLE_EQ(eval_expr("ca.pi"), std::numbers::pi);
}

TEST(Dialect, IndexingAndSlicingFollowPython) {
  EXPECT_DOUBLE_EQ(eval_expr("x[-1]"), 0.2);
  EXPECT_DOUBLE_EQ(eval_expr("x[-3]"), 0.3);
  EXPECT_THAT(eval_vector("x[:2] - [0, 0]"), NearVector(V({0.3, 0.1})));
  EXPECT_THAT(eval_vector("x[1:] - [0, 0]"), NearVector(V({0.1, 0.2})));
  EXPECT_THAT(eval_vector("x[0:3:2] + 0"), NearVector(V({0.3, 0.2})));
  EXPECT_THAT(eval_vector("x[::-1] + 0"), NearVector(V({0.2, 0.1, 0.3})));
  EXPECT_THAT(eval_vector("x[:10] + 0"), NearVector(V({0.3, 0.1, 0.2})));  // clamped
  EXPECT_THAT(eval_vector("x[-2:] + 0"), NearVector(V({0.1, 0.2})));
  EXPECT_DOUBLE_EQ(eval_expr("[1, 2, 3][1]"), 2.0);
  EXPECT_DOUBLE_EQ(eval_expr("x[1 + 1]"), 0.2);
}

TEST(Dialect, BroadcastingLikeNumpy) {
  EXPECT_THAT(eval_vector("x * 2 - x"), NearVector(V({0.3, 0.1, 0.2})));
  EXPECT_THAT(eval_vector("1 - x + x"), NearVector(V({1, 1, 1})));
  const auto v = eval_vector("x / [1, 2, 4]");
  EXPECT_DOUBLE_EQ(v[1], 0.05);
  EXPECT_DOUBLE_EQ(v[2], 0.05);
  EXPECT_THAT(eval_vector("x[0:1] + [1, 2, 3] - x[0]"), NearVector(V({1, 2, 3})));  // size 1
  EXPECT_THAT(eval_vector("x ** 2 - x * x"), NearVector(V({0, 0, 0})));
  // A list literal is a vector: + adds element-wise, it never concatenates.
  EXPECT_EQ(eval_vector("x + [0, 0, 0.1] - x").size(), 3u);
}

TEST(Dialect, EveryFunction) {
  EXPECT_NEAR(eval_expr("ca.norm_2([3, 4])"), 5.0, 1e-15);
  EXPECT_NEAR(eval_expr("np.linalg.norm([3, 4])"), 5.0, 1e-15);
  EXPECT_NEAR(eval_expr("np.linalg.norm([3, -4], 1)"), 7.0, 1e-15);
  EXPECT_NEAR(eval_expr("np.linalg.norm([3, -4], ord=np.inf)"), 4.0, 1e-15);
  EXPECT_NEAR(eval_expr("ca.norm_1([3, -4])"), 7.0, 1e-15);
  EXPECT_NEAR(eval_expr("ca.norm_inf([3, -4])"), 4.0, 1e-15);
  EXPECT_NEAR(eval_expr("ca.sumsqr([3, -4])"), 25.0, 1e-15);
  EXPECT_NEAR(eval_expr("ca.sum1([3, -4, 2])"), 1.0, 1e-15);
  EXPECT_NEAR(eval_expr("ca.dot([1, 2, 3], [4, 5, 6])"), 32.0, 1e-15);
  EXPECT_NEAR(eval_expr("np.dot(x, x)"), 0.14, 1e-15);
  EXPECT_THAT(eval_vector("ca.cross([1, 0, 0], [0, 1, 0]) + x * 0"), NearVector(V({0, 0, 1})));
  EXPECT_EQ(eval_vector("ca.vertcat(x[0], x[1:], 7) * 1").size(), 4u);
  EXPECT_NEAR(eval_expr("ca.sqrt(16)"), 4.0, 1e-15);
  EXPECT_NEAR(eval_expr("np.exp(0)"), 1.0, 1e-15);
  EXPECT_NEAR(eval_expr("np.log(np.exp(2))"), 2.0, 1e-15);
  EXPECT_NEAR(eval_expr("ca.sin(np.pi / 2)"), 1.0, 1e-15);
  EXPECT_NEAR(eval_expr("ca.cos(0)"), 1.0, 1e-15);
  EXPECT_NEAR(eval_expr("ca.tan(0.3)"), std::tan(0.3), 1e-15);
  EXPECT_NEAR(eval_expr("ca.atan2(1, -1)"), 3 * std::numbers::pi / 4, 1e-15);
  EXPECT_NEAR(eval_expr("ca.fabs(-2) + np.abs(-3) + abs(-4)"), 9.0, 1e-15);
  EXPECT_NEAR(eval_expr("ca.fmax(1, 2) + ca.fmin(1, 2)"), 3.0, 1e-15);
  EXPECT_NEAR(eval_expr("np.maximum(x[0], x[1]) + np.minimum(x[0], x[1])"), 0.4, 1e-15);
  EXPECT_NEAR(eval_expr("ca.if_else(x[0] > 0.25, 10, 20)"), 10.0, 1e-15);
  EXPECT_NEAR(eval_expr("ca.if_else(x[0] < 0.25, 10, 20)"), 20.0, 1e-15);
  EXPECT_THAT(eval_vector("ca.if_else(x > 0.15, 1, 0) + x * 0"), NearVector(V({1, 0, 1})));
  EXPECT_EQ(eval_vector("np.array([x[0], 2, 3]) * 1").size(), 3u);
}

TEST(Dialect, TimeVaryingCircleCompiles) {
  OdAnswer a;
  a.objective =
      "ca.norm_2(x - (red_cube.position + 0.05 * np.array([ca.cos(2 * t), ca.sin(2 * t), 0])))**2";
  EXPECT_NO_THROW(compile(a, Environment::from_scene(cube_scene())));
}

TEST(Dialect, InferredEnvironmentWithoutScene) {
  Environment env;
  env.infer_objects = true;
  OdAnswer a;
  a.objective = "ca.norm_2(x_left - pan.position)**2";
  a.equality_constraints = {"x_right[2] - x_left[2]"};
  const auto f = compile(a, env);
  EXPECT_EQ(f.objects_used, std::vector<std::string>{"pan"});
  EXPECT_EQ(f.arms, (std::vector<std::string>{"left", "right"}));
}

TEST(Dialect, CollisionStyleDetection) {
  OdAnswer a;
  a.objective = "ca.sumsqr(x - red_cube.position)";
  a.inequality_constraints = {"0.04 - ca.norm_2(x - blue_cube.position)", "x[2] - 0.3",
                              "0.05 - ca.norm_2(x[:2] - green_cube.position[:2])"};
  const auto f = compile(a, Environment::from_scene(cube_scene()));
  EXPECT_FALSE(f.inequalities[0].collision_arms.empty());
  EXPECT_TRUE(f.inequalities[1].collision_arms.empty());
  EXPECT_FALSE(f.inequalities[2].collision_arms.empty());
}

TEST(Dialect, VectorConstraintIsOneConstraintPerElement) {
  OdAnswer a;
  a.objective = "0";
  a.equality_constraints = {"x[:2] - blue_cube.position[:2]"};
  a.inequality_constraints = {"x - [1, 1, 1]", "psi - 1"};
  const auto f = compile(a, Environment::from_scene(cube_scene()));
  EXPECT_EQ(f.scalar_equalities(), 2u);
  EXPECT_EQ(f.scalar_inequalities(), 4u);
}

TEST(Dialect, ExpressionsSpanningLinesAndSpaces) {
  EXPECT_NEAR(eval_expr("ca.norm_2(\n  [3,\n   4]\n)"), 5.0, 1e-15);
  EXPECT_NEAR(eval_expr("[1, 2, 3,][2]"), 3.0, 1e-15);  // trailing comma
}

}  // namespace
}  // namespace narrate::dialect
