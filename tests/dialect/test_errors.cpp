// Rejected input gets a message with the field, the column, what was found and what was expected.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "helpers.hpp"

namespace narrate::dialect {
namespace {

using testing::cube_scene;
using ::testing::HasSubstr;
using testing::objective_error;
using testing::steak_scene;

std::vector<Diagnostic> diagnostics(const OdAnswer& a, const SceneState& s) {
  try {
    compile(a, Environment::from_scene(s));
  } catch (const DialectError& e) {
    return e.diagnostics();
  }
  return {};
}

TEST(DialectErrors, PaperTypoXRigIsRejectedWithPosition) {
  OdAnswer a;
  a.objective =
      "ca.norm_2(x_left[:3]-(stove.x[:3]+[0, 0, 0.1]))**2 + "
      "ca.norm_2(x_rig[:3]ht-(stove[:3]+[0, 0, 0.1]))**2";
  const auto d = diagnostics(a, steak_scene());
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].field, "objective");
  EXPECT_EQ(d[0].column, 73);  // the stray `ht`
  EXPECT_THAT(d[0].to_string(), HasSubstr("unexpected name `ht` after a complete expression"));
}

TEST(DialectErrors, SyntaxCheckWithoutASceneFindsEveryBadFieldButNotNames) {
  OdAnswer a;
  a.objective = "ca.norm_2(x_rig - stove.position)";  // names are checked against a scene later
  a.equality_constraints = {"x[2] - (0.1"};
  a.inequality_constraints = {"", "x[0] ** ** 2"};
  try {
    check_syntax(a);
    FAIL() << "accepted";
  } catch (const DialectError& e) {
    ASSERT_EQ(e.diagnostics().size(), 3u);
    EXPECT_EQ(e.diagnostics()[0].field, "equality_constraints[0]");
    EXPECT_EQ(e.diagnostics()[1].field, "inequality_constraints[0]");
    EXPECT_EQ(e.diagnostics()[2].field, "inequality_constraints[1]");
    EXPECT_GT(e.diagnostics()[2].column, 0);
  }
  a.equality_constraints.clear();
  a.inequality_constraints.clear();
  EXPECT_NO_THROW(check_syntax(a));
}

TEST(DialectErrors, UnknownNameSuggestsTheClosest) {
  OdAnswer a;
  a.objective = "ca.norm_2(x_rig - stove.position)";
  const auto d = diagnostics(a, steak_scene());
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].to_string(),
            "objective: unknown name `x_rig` at col 11 \xE2\x80\x94 did you mean `x_right`?");
}

TEST(DialectErrors, ObjectUsedAsValue) {
  EXPECT_THAT(objective_error("ca.norm_2(x - blue_cube)"),
              HasSubstr("`blue_cube` is an object, not a value at col 15"));
  EXPECT_THAT(objective_error("ca.norm_2(x - blue_cube)"), HasSubstr("blue_cube.position"));
}

TEST(DialectErrors, HostileInputIsNeverExecuted) {
  EXPECT_THAT(objective_error("__import__('os').system('rm -rf /')"),
              HasSubstr("`__import__` is not allowed at col 1"));
  EXPECT_THAT(objective_error("eval('1')"), HasSubstr("string"));
  EXPECT_THAT(objective_error("lambda: 1"), HasSubstr("unexpected `lambda`"));
  EXPECT_THAT(objective_error("import os"), HasSubstr("unexpected `import`"));
  EXPECT_THAT(objective_error("x.__class__"), HasSubstr("`__class__` is not allowed"));
  EXPECT_THAT(objective_error("open"), HasSubstr("unknown name `open`"));
  EXPECT_THAT(objective_error("np.load(1)"), HasSubstr("unknown function `np.load`"));
}

TEST(DialectErrors, UnbalancedBrackets) {
  EXPECT_THAT(objective_error("ca.norm_2(x - [1, 2, 3]"),
              HasSubstr("expected `,` or `)`, found the end of the expression at col 24"));
  EXPECT_THAT(objective_error("ca.norm_2(x - [1, 2, 3]"),
              HasSubstr("unbalanced bracket opened at col 10"));
  EXPECT_THAT(objective_error("(x[0] + 1))"), HasSubstr("unbalanced `)`"));
  EXPECT_THAT(objective_error("x[0"), HasSubstr("expected `]`"));
  EXPECT_THAT(objective_error("[1, 2"), HasSubstr("unbalanced bracket opened at col 1"));
}

TEST(DialectErrors, SizeMismatch) {
  EXPECT_THAT(objective_error("ca.norm_2(x - [1, 2])"),
              HasSubstr("cannot subtract vectors of size 3 and 2 at col 13"));
  EXPECT_THAT(objective_error("ca.sumsqr(x + x[:2])"),
              HasSubstr("cannot add vectors of size 3 and 2"));
  EXPECT_THAT(objective_error("ca.dot(x, [1, 2])"),
              HasSubstr("dot product of vectors of size 3 and 2"));
  EXPECT_THAT(objective_error("ca.sumsqr(ca.cross(x, [1, 2]))"), HasSubstr("two 3-vectors"));
  EXPECT_THAT(objective_error("x - blue_cube.position"),
              HasSubstr("must be a scalar, found a vector of size 3"));
}

TEST(DialectErrors, UnknownObjectsAndAttributes) {
  EXPECT_THAT(objective_error("ca.norm_2(x - purple_cube.position)"),
              HasSubstr("unknown object `purple_cube` at col 15"));
  EXPECT_THAT(objective_error("ca.norm_2(x - blue_cub.position)"),
              HasSubstr("did you mean `blue_cube`?"));
  EXPECT_THAT(objective_error("ca.norm_2(x - blue_cube.positon)"),
              HasSubstr("unknown attribute `positon` of object `blue_cube`"));
  EXPECT_THAT(objective_error("ca.norm_2(x - blue_cube.positon)"),
              HasSubstr("did you mean `position`?"));
  EXPECT_THAT(objective_error("ca.norm_2(x.position)"), HasSubstr("already the gripper position"));
}

TEST(DialectErrors, WrongArmNaming) {
  EXPECT_THAT(objective_error("ca.norm_2(x_left - blue_cube.position)"),
              HasSubstr("single-arm scene: use `x`"));
  EXPECT_THAT(objective_error("ca.norm_2(x - pan.position)", steak_scene()),
              HasSubstr("two-arm scene: use `x_left` or `x_right`"));
}

TEST(DialectErrors, EmptyAndWhitespace) {
  EXPECT_THAT(objective_error(""), HasSubstr("objective: is empty"));
  EXPECT_THAT(objective_error("   \n "), HasSubstr("objective: is empty"));
  OdAnswer a;
  a.objective = "0";
  a.inequality_constraints = {""};
  const auto d = diagnostics(a, cube_scene());
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].field, "inequality_constraints[0]");
}

TEST(DialectErrors, OneMegabyteExpressionIsRejectedQuickly) {
  std::string huge = "x[0]";
  while (huge.size() < (1u << 20)) huge += " + x[0]";
  EXPECT_THAT(objective_error(huge), HasSubstr("characters long; the limit is 4096"));
}

TEST(DialectErrors, DeepNestingIsBounded) {
  const std::string deep = std::string(200, '(') + "1" + std::string(200, ')');
  EXPECT_THAT(objective_error(deep), HasSubstr("nesting deeper than"));
  std::string calls = "x[0]";
  for (int i = 0; i < 100; ++i) calls = "ca.sin(" + calls + ")";
  EXPECT_THAT(objective_error(calls), HasSubstr("nesting deeper than"));
}

TEST(DialectErrors, TooManyConstraints) {
  OdAnswer a;
  a.objective = "0";
  a.inequality_constraints.assign(100, "x[0] - 1");
  const auto d = diagnostics(a, cube_scene());
  ASSERT_FALSE(d.empty());
  EXPECT_THAT(d[0].to_string(), HasSubstr("the limit is 64"));
}

TEST(DialectErrors, GraphSizeIsBounded) {
  Limits limits;
  limits.max_graph_nodes = 200;
  std::string e = "x[0]";
  for (int i = 0; i < 150; ++i) e += " + ca.sin(x[1] * " + std::to_string(i + 2) + ")";
  try {
    compile(testing::objective_only(e), Environment::from_scene(cube_scene()), limits);
    FAIL() << "expected a rejection";
  } catch (const DialectError& err) {
    EXPECT_THAT(err.what(), HasSubstr("objective: the expression is too complex"));
  }
}

TEST(DialectErrors, IndexErrors) {
  EXPECT_THAT(objective_error("x[3]"), HasSubstr("index 3 is out of range for a vector of size 3"));
  EXPECT_THAT(objective_error("x[3]"), HasSubstr("the yaw is `psi`"));
  EXPECT_THAT(objective_error("x[0.5]"), HasSubstr("must be an integer"));
  EXPECT_THAT(objective_error("x[psi]"), HasSubstr("must be a constant integer"));
  EXPECT_THAT(objective_error("psi[0]"), HasSubstr("cannot index a scalar"));
  EXPECT_THAT(objective_error("ca.sumsqr(x[3:])"), HasSubstr("selects no elements"));
  EXPECT_THAT(objective_error("x[::0][0]"), HasSubstr("step cannot be zero"));
  EXPECT_THAT(objective_error("x[0, 1]"), HasSubstr("multi-dimensional"));
}

TEST(DialectErrors, PythonIsmsGetHints) {
  EXPECT_THAT(objective_error("x[0]^2"), HasSubstr("use `**` for powers"));
  EXPECT_THAT(objective_error("1 if x[0] > 0 else 2"), HasSubstr("ca.if_else"));
  EXPECT_THAT(objective_error("x[0] = 1"), HasSubstr("`=` assigns"));
  EXPECT_THAT(objective_error("x @ x"), HasSubstr("ca.dot"));
  EXPECT_THAT(objective_error("x[0] // 2"), HasSubstr("floor division"));
  EXPECT_THAT(objective_error("0 < x[0] < 1"), HasSubstr("chained comparisons"));
  EXPECT_THAT(objective_error("(1, 2)"), HasSubstr("tuples"));
  EXPECT_THAT(objective_error("ca.sumsqr([[1, 2], [3, 4]])"), HasSubstr("nested lists"));
  EXPECT_THAT(objective_error("ca.norm2(x)"), HasSubstr("did you mean `ca.norm_2`?"));
  EXPECT_THAT(objective_error("max(1, 2)"), HasSubstr("ca.fmax"));
  EXPECT_THAT(objective_error("pi"), HasSubstr("`np.pi`"));
  EXPECT_THAT(objective_error("ca.sqrt(1, 2)"), HasSubstr("takes 1 argument, found 2"));
  EXPECT_THAT(objective_error("ca.sqrt(x=1)"), HasSubstr("no keyword argument"));
  EXPECT_THAT(objective_error("2j"), HasSubstr("complex"));
}

TEST(DialectErrors, NonFiniteConstants) {
  EXPECT_THAT(objective_error("1 / 0"), HasSubstr("non-finite constant"));
  EXPECT_THAT(objective_error("ca.log(0) + x[0]"), HasSubstr("non-finite constant"));
  EXPECT_THAT(objective_error("ca.sqrt(-1)"), HasSubstr("non-finite constant"));
}

TEST(DialectErrors, ConstantConstraintsAreRejected) {
  OdAnswer a;
  a.objective = "0";
  a.equality_constraints = {"blue_cube.size - 0.04"};
  a.inequality_constraints = {"[x[0], 1]"};
  const auto d = diagnostics(a, cube_scene());
  ASSERT_EQ(d.size(), 2u);
  EXPECT_THAT(d[0].to_string(), HasSubstr("does not depend on any decision variable"));
  EXPECT_THAT(d[1].to_string(), HasSubstr("element 1 does not depend"));
}

TEST(DialectErrors, EveryBadFieldIsReported) {
  OdAnswer a;
  a.objective = "ca.norm_2(x - red)";
  a.equality_constraints = {"x[0] +"};
  a.inequality_constraints = {"ok - 1", "x[2] - 0.5"};
  const auto d = diagnostics(a, cube_scene());
  ASSERT_EQ(d.size(), 3u);
  EXPECT_EQ(d[0].field, "objective");
  EXPECT_EQ(d[1].field, "equality_constraints[0]");
  EXPECT_EQ(d[2].field, "inequality_constraints[0]");
}

TEST(DialectErrors, MixedArmNamingWithoutScene) {
  Environment env;
  env.infer_objects = true;
  OdAnswer a;
  a.objective = "ca.sumsqr(x - x_left)";
  try {
    compile(a, env);
    FAIL();
  } catch (const DialectError& e) {
    EXPECT_THAT(e.what(), HasSubstr("mixes single-arm names"));
  }
}

}  // namespace
}  // namespace narrate::dialect
