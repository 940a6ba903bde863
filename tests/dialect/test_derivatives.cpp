// Exact first and second derivatives of every function of the dialect against central finite
// differences at random points, and finiteness at the non-smooth points.

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <random>

#include "common/finite_difference.hpp"
#include "helpers.hpp"
#include "narrate/symbolic/tape.hpp"

namespace narrate::dialect {
namespace {

using symbolic::NodeId;

struct Compiled {
  Formulation f;
  std::vector<NodeId> wrt;  // x (3), psi, dx (3)
  std::vector<double> base;
};

Compiled compile_expr(const std::string& expr) {
  Compiled c{compile(testing::objective_only(expr), Environment::from_scene(testing::cube_scene())),
             {},
             {}};
  for (const auto& s : c.f.layout.symbols())
    if (s.decision)
      for (std::uint32_t i = 0; i < s.size; ++i) c.wrt.push_back(c.f.graph->input(s.offset + i));
  c.base.resize(c.f.layout.size());
  c.f.layout.fill(testing::cube_scene(), c.base);
  return c;
}

std::uint32_t index_of(const Compiled& c, NodeId w) {
  return static_cast<std::uint32_t>((*c.f.graph)[w].value);
}

// Checks gradient and Hessian of `expr` at `points` random decision-variable vectors against
// central differences (tests/common/finite_difference.hpp): the gradient against differences of
// the value, the Hessian against differences of the exact gradient.
void check_derivatives(const std::string& expr, int points = 20, double lo = -0.8,
                       double hi = 0.8) {
  SCOPED_TRACE(expr);
  Compiled c = compile_expr(expr);
  auto& g = *c.f.graph;
  const auto grad = g.gradient(c.f.objective, c.wrt);
  const auto hess = g.hessian_lower(c.f.objective, c.wrt);
  std::vector<NodeId> outs = {c.f.objective};
  outs.insert(outs.end(), grad.begin(), grad.end());
  for (const auto& e : hess) outs.push_back(e.node);
  auto tape = std::make_shared<symbolic::Tape>(g, outs, c.f.layout.size());
  symbolic::Evaluator ev(tape, 1);
  const Eigen::Index n = static_cast<Eigen::Index>(c.wrt.size());
  std::vector<double> in = c.base;
  // The tape's outputs with the decision variables at w (the other inputs from the scene).
  auto eval = [&](const Eigen::VectorXd& w) {
    for (Eigen::Index j = 0; j < n; ++j) in[index_of(c, c.wrt[j])] = w[j];
    for (std::uint32_t i = 0; i < in.size(); ++i) ev.input(i)[0] = in[i];
    ev.run();
    Eigen::VectorXd out(static_cast<Eigen::Index>(outs.size()));
    for (std::uint32_t k = 0; k < outs.size(); ++k) out[k] = ev.output(k)[0];
    return out;
  };
  const auto value = [&](const Eigen::VectorXd& w) { return eval(w)[0]; };
  const narrate::testing::VectorFunction gradient = [&](const Eigen::VectorXd& w) {
    return Eigen::VectorXd(eval(w).segment(1, n));
  };
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(lo, hi);
  for (int p = 0; p < points; ++p) {
    Eigen::VectorXd w(n);
    for (Eigen::Index j = 0; j < n; ++j) w[j] = u(rng);
    const Eigen::VectorXd v = eval(w);
    // Reference: the tape and the graph's evaluator agree.
    ASSERT_NEAR(v[0], g.evaluate(c.f.objective, in), 1e-12 * (1 + std::fabs(v[0])));
    EXPECT_LE(narrate::testing::relative_error(v.segment(1, n),
                                               narrate::testing::central_gradient(value, w)),
              1e-6)
        << "gradient at point " << p;
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
    for (std::size_t k = 0; k < hess.size(); ++k) H(hess[k].row, hess[k].col) = v[1 + n + k];
    const Eigen::MatrixXd fd = narrate::testing::central_jacobian(gradient, w);
    // Lower triangle (the exact Hessian's); the differences give the full, symmetric matrix.
    const Eigen::MatrixXd fd_lower = fd.triangularView<Eigen::Lower>();
    const Eigen::MatrixXd exact_lower = H.triangularView<Eigen::Lower>();
    EXPECT_LE(narrate::testing::relative_error(exact_lower, fd_lower), 1e-5)
        << "Hessian at point " << p;
  }
}

TEST(Derivatives, Arithmetic) {
  check_derivatives("x[0] * x[1] + x[2] / (2 + psi) - x[0] ** 3 + 2 ** x[1]");
  check_derivatives("-x[0] ** 2 * psi + (x[1] - x[2]) ** 2 / 3");
  check_derivatives("(x[0]**2 + 1) ** 0.7 + (x[1]**2 + 2) ** -1.5");
  check_derivatives("(x[0]**2 + 1) ** (psi + 2)");
  check_derivatives("ca.sum1(dx * x) + dx[0] * psi");
}

TEST(Derivatives, Norms) {
  check_derivatives("ca.norm_2(x - blue_cube.position)");
  check_derivatives("ca.norm_2(x - blue_cube.position)**2");
  check_derivatives("np.linalg.norm(x[:2] - red_cube.position[:2])");
  check_derivatives("ca.norm_1(x - blue_cube.position)");
  check_derivatives("ca.norm_inf(x - blue_cube.position)");
  check_derivatives("np.linalg.norm(x - red_cube.position, 1) + np.linalg.norm(x, ord=np.inf)");
  check_derivatives("ca.sumsqr(x - blue_cube.position)");
  check_derivatives("red_cube.size - ca.norm_2(x - red_cube.position)");
}

TEST(Derivatives, VectorFunctions) {
  check_derivatives("ca.dot(x, dx) + np.dot(x, [1, 2, 3])");
  check_derivatives("ca.sumsqr(ca.cross(x, dx))");
  check_derivatives("ca.sumsqr(ca.vertcat(x, psi, dx[0]) * [1, 2, 3, 4, 5])");
  check_derivatives("ca.sum1(np.array([x[0] * psi, x[1], x[2] ** 2]))");
}

TEST(Derivatives, Elementary) {
  check_derivatives("ca.sqrt(x[0]**2 + 0.5) + ca.exp(x[1]) + ca.log(x[2]**2 + 1)");
  check_derivatives("ca.sin(x[0] * psi) + ca.cos(x[1]) * ca.tan(x[2] * 0.5)");
  check_derivatives("ca.atan2(x[1], x[0] - 2) + ca.atan2(psi, 1)");
  check_derivatives("ca.fabs(x[0] - 0.1) * np.abs(x[1]) + abs(psi)");
}

TEST(Derivatives, PiecewiseFunctions) {
  check_derivatives("ca.fmax(x[0], x[1]) ** 2 + ca.fmin(x[2], psi) * x[0]");
  check_derivatives("np.maximum(x[0] ** 2, 0.1) + np.minimum(x[1], x[2] ** 3)");
  check_derivatives(
      "ca.if_else(x[0] > x[1], x[0] ** 2, ca.sin(x[1])) + ca.if_else(psi <= 0, psi, -psi)");
  check_derivatives("ca.if_else(x[0] == 0.123, 1, x[2] ** 2) + ca.if_else(x[1] != 2, x[1], 0)");
  check_derivatives("ca.if_else(x[0] >= 0, x[0], 0) + ca.if_else(x[1] < 0, x[1] ** 2, 0)");
}

TEST(Derivatives, TimeVaryingObjective) {
  check_derivatives(
      "ca.norm_2(x - (red_cube.position + 0.05 * np.array([ca.cos(2 * t + psi), ca.sin(2 * t), "
      "0])))**2");
}

// At the non-smooth points, first and second derivatives are finite (not NaN or inf).
void check_finite_at(const std::string& expr, const std::vector<std::pair<int, double>>& at) {
  SCOPED_TRACE(expr);
  Compiled c = compile_expr(expr);
  auto& g = *c.f.graph;
  std::vector<double> in = c.base;
  for (auto [k, v] : at) in[index_of(c, c.wrt[k])] = v;
  for (NodeId d : g.gradient(c.f.objective, c.wrt)) EXPECT_TRUE(std::isfinite(g.evaluate(d, in)));
  for (const auto& e : g.hessian_lower(c.f.objective, c.wrt))
    EXPECT_TRUE(std::isfinite(g.evaluate(e.node, in)));
}

TEST(Derivatives, FiniteAtNonSmoothPoints) {
  // x = blue_cube.position exactly: norms at zero.
  const auto& b = testing::cube_scene().objects[0].position;
  const std::vector<std::pair<int, double>> at_cube = {{0, b[0]}, {1, b[1]}, {2, b[2]}};
  check_finite_at("ca.norm_2(x - blue_cube.position)", at_cube);
  check_finite_at("np.linalg.norm(x - blue_cube.position)", at_cube);
  check_finite_at("ca.norm_1(x - blue_cube.position)", at_cube);
  check_finite_at("ca.norm_inf(x - blue_cube.position)", at_cube);
  check_finite_at("0.02 - ca.norm_2(x - blue_cube.position)", at_cube);
  check_finite_at("ca.fabs(x[0])", {{0, 0.0}});
  check_finite_at("ca.sqrt(x[0] ** 2)", {{0, 0.0}});
  check_finite_at("ca.sqrt(ca.fabs(x[0]))", {{0, 0.0}});
  check_finite_at("ca.atan2(x[1], x[0])", {{0, 0.0}, {1, 0.0}});
  check_finite_at("ca.fmax(x[0], x[1])", {{0, 0.3}, {1, 0.3}});
  check_finite_at("ca.fabs(x[0]) ** 0.5", {{0, 0.0}});
}

TEST(Derivatives, SquaredNormIsExactAtItsMinimum) {
  // d2/dx2 of |x - p|^2 is 2 I everywhere, including at x = p.
  Compiled c = compile_expr("ca.norm_2(x - blue_cube.position)**2");
  auto& g = *c.f.graph;
  const auto h = g.hessian_lower(c.f.objective, c.wrt);
  ASSERT_EQ(h.size(), 3u);
  for (const auto& e : h) {
    EXPECT_EQ(e.row, e.col);
    EXPECT_TRUE(g.is_constant(e.node, 2.0));
  }
}

}  // namespace
}  // namespace narrate::dialect
