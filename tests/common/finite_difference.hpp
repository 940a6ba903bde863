#pragma once
// Central finite differences, the one reference every derivative test compares against.
// Header-only and Eigen-only so every suite can use it.

#include <Eigen/Core>
#include <functional>

namespace narrate::testing {

/// A vector function of a vector, the shape every helper below differentiates.
using VectorFunction = std::function<Eigen::VectorXd(const Eigen::VectorXd&)>;

/// Jacobian of f at x by central differences (rows: outputs, columns: inputs); error O(h²).
inline Eigen::MatrixXd central_jacobian(const VectorFunction& f, const Eigen::VectorXd& x,
                                        double h = 1e-6) {
  const Eigen::VectorXd f0 = f(x);
  Eigen::MatrixXd J(f0.size(), x.size());
  Eigen::VectorXd xp = x, xm = x;
  for (Eigen::Index j = 0; j < x.size(); ++j) {
    xp[j] = x[j] + h;
    xm[j] = x[j] - h;
    J.col(j) = (f(xp) - f(xm)) / (2.0 * h);
    xp[j] = xm[j] = x[j];
  }
  return J;
}

/// Gradient of a scalar function at x by central differences.
inline Eigen::VectorXd central_gradient(const std::function<double(const Eigen::VectorXd&)>& f,
                                        const Eigen::VectorXd& x, double h = 1e-6) {
  const VectorFunction as_vector = [&](const Eigen::VectorXd& v) {
    return Eigen::VectorXd::Constant(1, f(v));
  };
  return central_jacobian(as_vector, x, h).row(0).transpose();
}

/// Derivative of f at x along the direction d: (f(x + h d) - f(x - h d)) / 2h.
inline Eigen::VectorXd central_directional(const VectorFunction& f, const Eigen::VectorXd& x,
                                           const Eigen::VectorXd& d, double h = 1e-6) {
  return (f(x + h * d) - f(x - h * d)) / (2.0 * h);
}

/// Largest entry-wise error of `exact` against `reference`, relative to 1 + |reference|: the
/// figure the derivative tests bound.
inline double relative_error(const Eigen::MatrixXd& exact, const Eigen::MatrixXd& reference) {
  return ((exact - reference).array().abs() / (1.0 + reference.array().abs())).maxCoeff();
}

}  // namespace narrate::testing
