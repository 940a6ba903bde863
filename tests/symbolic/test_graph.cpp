#include <gtest/gtest.h>

#include <cmath>

#include "narrate/symbolic/graph.hpp"

namespace narrate::symbolic {
namespace {

TEST(Graph, SharesEqualExpressions) {
  Graph g;
  const NodeId x = g.input(0), y = g.input(1);
  EXPECT_EQ(g.add(x, y), g.add(y, x));
  EXPECT_EQ(g.mul(g.sub(x, y), g.sub(x, y)), g.mul(g.sub(x, y), g.sub(x, y)));
  EXPECT_EQ(g.constant(0.0), g.constant(-0.0));
}

TEST(Graph, FoldsConstantsAndSimplifies) {
  Graph g;
  const NodeId x = g.input(0);
  EXPECT_TRUE(g.is_constant(g.add(g.constant(2), g.constant(3)), 5.0));
  EXPECT_EQ(g.add(x, g.constant(0)), x);
  EXPECT_EQ(g.mul(x, g.constant(1)), x);
  EXPECT_TRUE(g.is_constant(g.mul(x, g.constant(0)), 0.0));
  EXPECT_EQ(g.neg(g.neg(x)), x);
  EXPECT_TRUE(g.is_constant(g.sub(x, x), 0.0));
  // sqrt(s)**2 == s when s is provably non-negative (norm_2(v)**2 -> sumsqr(v)).
  const NodeId s = g.add(g.mul(x, x), g.constant(1.0));
  EXPECT_EQ(g.powc(g.unary(Op::Sqrt, s), 2.0), s);
  // ...but not when it might be negative (sqrt of a negative is NaN, not the value).
  EXPECT_NE(g.powc(g.unary(Op::Sqrt, x), 2.0), x);
}

TEST(Graph, EvaluatesPythonSemantics) {
  Graph g;
  const NodeId x = g.input(0);
  const double in[] = {-3.0};
  EXPECT_DOUBLE_EQ(g.evaluate(g.neg(g.powc(x, 2.0)), in), -9.0);
  EXPECT_DOUBLE_EQ(g.evaluate(g.unary(Op::Abs, x), in), 3.0);
  EXPECT_DOUBLE_EQ(
      g.evaluate(g.if_else(g.binary(Op::Lt, x, g.constant(0)), g.constant(1), g.constant(2)), in),
      1.0);
  EXPECT_DOUBLE_EQ(g.evaluate(g.div_safe(x, g.constant(0.0)), in), 0.0);
}

TEST(Graph, GradientOfProductAndQuotient) {
  Graph g;
  const NodeId x = g.input(0), y = g.input(1);
  const NodeId f = g.div(g.mul(x, y), g.add(y, g.constant(1)));
  const NodeId wrt[] = {x, y};
  const auto grad = g.gradient(f, wrt);
  const double in[] = {2.0, 3.0};
  EXPECT_NEAR(g.evaluate(grad[0], in), 3.0 / 4.0, 1e-14);
  EXPECT_NEAR(g.evaluate(grad[1], in), 2.0 / 16.0, 1e-14);
}

TEST(Graph, HessianOfSumOfSquaresIsConstant) {
  Graph g;
  const NodeId x = g.input(0), y = g.input(1);
  const NodeId f = g.add(g.mul(x, x), g.mul(g.constant(3), g.mul(y, y)));
  const NodeId wrt[] = {x, y};
  const auto h = g.hessian_lower(f, wrt);
  ASSERT_EQ(h.size(), 2u);
  EXPECT_TRUE(g.is_constant(h[0].node, 2.0));
  EXPECT_TRUE(g.is_constant(h[1].node, 6.0));
}

TEST(Graph, NormGradientIsFiniteAtZero) {
  Graph g;
  const NodeId x = g.input(0), y = g.input(1);
  const NodeId n = g.unary(Op::Sqrt, g.add(g.mul(x, x), g.mul(y, y)));
  const NodeId wrt[] = {x, y};
  const auto grad = g.gradient(n, wrt);
  const auto hess = g.hessian_lower(n, wrt);
  const double zero[] = {0.0, 0.0};
  for (NodeId d : grad) EXPECT_TRUE(std::isfinite(g.evaluate(d, zero)));
  for (const auto& e : hess) EXPECT_TRUE(std::isfinite(g.evaluate(e.node, zero)));
}

TEST(Graph, SubstituteReplacesInputs) {
  Graph g;
  const NodeId x = g.input(0);
  const NodeId f = g.mul(x, x);
  std::unordered_map<std::uint32_t, NodeId> rep{{0u, g.add(g.input(1), g.constant(1))}};
  const NodeId roots[] = {f};
  const NodeId h = g.substitute(roots, rep)[0];
  const double in[] = {100.0, 2.0};
  EXPECT_DOUBLE_EQ(g.evaluate(h, in), 9.0);
}

TEST(Graph, NodeLimitIsEnforced) {
  Graph g(50);
  NodeId acc = g.input(0);
  EXPECT_THROW(
      {
        for (int i = 0; i < 100; ++i) acc = g.mul(g.add(acc, g.constant(i + 2.0)), g.input(1));
      },
      GraphLimitError);
}

}  // namespace
}  // namespace narrate::symbolic
