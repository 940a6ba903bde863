// The horizon NLP's derivatives as Ipopt receives them (objective gradient, constraint Jacobian,
// Lagrangian Hessian of all stages, with the velocity substitution, the gripper points and the
// regularisation) against central differences of the NLP's own values.

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <limits>
#include <memory>
#include <random>

#include "common/finite_difference.hpp"
#include "horizon_nlp.hpp"  // pipeline/mpc/src
#include "mpc/scenarios.hpp"

namespace narrate::mpc {
namespace {

using narrate::testing::central_gradient;
using narrate::testing::central_jacobian;
using narrate::testing::relative_error;

// An NLP set up at a scene, and its functions as dense Eigen objects of the decision vector.
class DenseNlp {
 public:
  DenseNlp(const dialect::OdAnswer& answer, const SceneState& scene) {
    const auto arms = scene.arm_names();
    auto program = std::make_shared<StageProgram>(
        dialect::compile(answer, dialect::Environment::from_scene(scene)), arms, StageOptions{});
    nlp_ = new HorizonNlp(program, MpcOptions{});
    nlp_->set_scene(scene, arms);
    Ipopt::TNLP::IndexStyleEnum style;
    nlp_->get_nlp_info(n_, m_, nnz_jac_, nnz_h_, style);
    jac_rows_.resize(nnz_jac_);
    jac_cols_.resize(nnz_jac_);
    nlp_->eval_jac_g(n_, nullptr, true, m_, nnz_jac_, jac_rows_.data(), jac_cols_.data(), nullptr);
    hess_rows_.resize(nnz_h_);
    hess_cols_.resize(nnz_h_);
    nlp_->eval_h(n_, nullptr, true, 1.0, m_, nullptr, true, nnz_h_, hess_rows_.data(),
                 hess_cols_.data(), nullptr);
  }
  int n() const { return n_; }
  int m() const { return m_; }
  const std::vector<double>& measured() const { return nlp_->measured(); }

  // A failed evaluation gives NaN, which no comparison below accepts.
  double f(const Eigen::VectorXd& z) {
    double v = 0.0;
    return nlp_->eval_f(n_, z.data(), true, v) ? v : kNaN;
  }
  Eigen::VectorXd grad_f(const Eigen::VectorXd& z) {
    Eigen::VectorXd g(n_);
    if (!nlp_->eval_grad_f(n_, z.data(), true, g.data())) g.setConstant(kNaN);
    return g;
  }
  Eigen::VectorXd g(const Eigen::VectorXd& z) {
    Eigen::VectorXd v(m_);
    if (!nlp_->eval_g(n_, z.data(), true, m_, v.data())) v.setConstant(kNaN);
    return v;
  }
  Eigen::MatrixXd jacobian(const Eigen::VectorXd& z) {
    std::vector<double> values(nnz_jac_);
    if (!nlp_->eval_jac_g(n_, z.data(), true, m_, nnz_jac_, nullptr, nullptr, values.data()))
      values.assign(nnz_jac_, kNaN);
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(m_, n_);
    for (int k = 0; k < nnz_jac_; ++k) J(jac_rows_[k], jac_cols_[k]) += values[k];
    return J;
  }
  /// The Lagrangian Hessian sigma H_f + sum lambda_i H_gi as Ipopt gets it: lower triangle.
  Eigen::MatrixXd hessian_lower(const Eigen::VectorXd& z, double sigma, const Eigen::VectorXd& l) {
    std::vector<double> values(nnz_h_);
    if (!nlp_->eval_h(n_, z.data(), true, sigma, m_, l.data(), true, nnz_h_, nullptr, nullptr,
                      values.data()))
      values.assign(nnz_h_, kNaN);
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n_, n_);
    for (int k = 0; k < nnz_h_; ++k) {
      EXPECT_GE(hess_rows_[k], hess_cols_[k]) << "Ipopt takes the lower triangle";
      H(hess_rows_[k], hess_cols_[k]) += values[k];
    }
    return H;
  }

 private:
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  Ipopt::SmartPtr<HorizonNlp> nlp_;
  Ipopt::Index n_ = 0, m_ = 0, nnz_jac_ = 0, nnz_h_ = 0;
  std::vector<Ipopt::Index> jac_rows_, jac_cols_, hess_rows_, hess_cols_;
};

// Stages spread around the measured state (norms away from their non-smooth points).
Eigen::VectorXd spread_states(const DenseNlp& nlp, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.03, 0.03);
  const auto& s0 = nlp.measured();
  const int S = static_cast<int>(s0.size());
  Eigen::VectorXd z(nlp.n());
  for (int i = 0; i < nlp.n(); ++i) z[i] = s0[i % S] + 0.01 * (i / S) + u(rng);
  return z;
}

void check(const dialect::OdAnswer& answer, const SceneState& scene) {
  DenseNlp nlp(answer, scene);
  for (unsigned seed = 1; seed <= 3; ++seed) {
    SCOPED_TRACE(seed);
    const Eigen::VectorXd z = spread_states(nlp, seed);
    EXPECT_LE(
        relative_error(nlp.grad_f(z),
                       central_gradient([&](const Eigen::VectorXd& w) { return nlp.f(w); }, z)),
        1e-6);
    EXPECT_LE(
        relative_error(nlp.jacobian(z),
                       central_jacobian([&](const Eigen::VectorXd& w) { return nlp.g(w); }, z)),
        1e-6);
    // Hessian of the Lagrangian from differences of its exact gradient.
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const double sigma = 0.5 + 0.5 * std::fabs(u(rng));
    Eigen::VectorXd lambda(nlp.m());
    for (int i = 0; i < nlp.m(); ++i) lambda[i] = u(rng);
    const Eigen::MatrixXd fd = central_jacobian(
        [&](const Eigen::VectorXd& w) -> Eigen::VectorXd {
          return sigma * nlp.grad_f(w) + nlp.jacobian(w).transpose() * lambda;
        },
        z);
    const Eigen::MatrixXd fd_lower = fd.triangularView<Eigen::Lower>();
    const Eigen::MatrixXd exact = nlp.hessian_lower(z, sigma, lambda);
    ASSERT_GT(exact.cwiseAbs().maxCoeff(), 0.1) << "premise: a Hessian worth comparing";
    EXPECT_LE(relative_error(exact, fd_lower), 1e-5);
  }
}

TEST(HorizonNlp, OneArmCollisionConstraintsMatchFiniteDifferences) {
  check(scenarios::above_blue_avoiding_cubes(), scenarios::cubes(3));
}

TEST(HorizonNlp, TwoArmsDistanceAndCollisionMatchFiniteDifferences) {
  check(scenarios::carry_pan_to_burner_around_kettle(), scenarios::carry_pan(2));
}

TEST(HorizonNlp, VelocityAndYawTermsMatchFiniteDifferences) {
  dialect::OdAnswer a;
  a.objective = "ca.sumsqr(dx - [0.1, 0, 0]) + (psi - 0.5)**2 + ca.sin(psi) * ca.norm_2(x - x0)";
  a.inequality_constraints = {"ca.norm_2(dx) - 0.15"};
  SceneState scene = scenarios::cubes(1);
  scene.arms[0].position = {0.3, 0.0, 0.3};
  scene.arms[0].x0 = {0.28, 0.02, 0.25};
  check(a, scene);
}

}  // namespace
}  // namespace narrate::mpc
