#pragma once
// Test helpers for the KKT solver: Ipopt's augmented systems as MPC horizons produce them, the
// MA27 calling protocol exactly as Ipopt 3.11's Ma27TSolverInterface follows it, and dense
// references (equilibrated eigenvalues for the inertia, backward error for solutions).

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "narrate/kkt/ma27_interface.hpp"

namespace narrate::kkt::testing {

/// A symmetric matrix as triplets from either triangle; duplicates add up (as in Ipopt).
struct Triplets {
  int n = 0;
  std::vector<int> rows, cols;
  std::vector<double> values;
  void add(int r, int c, double v) {
    rows.push_back(r);
    cols.push_back(c);
    values.push_back(v);
  }
  Eigen::MatrixXd dense() const {
    Eigen::MatrixXd m = Eigen::MatrixXd::Zero(n, n);
    for (std::size_t k = 0; k < rows.size(); ++k) {
      m(rows[k], cols[k]) += values[k];
      if (rows[k] != cols[k]) m(cols[k], rows[k]) += values[k];
    }
    return m;
  }
};

/// The shape of an MPC horizon's interior-point KKT system.
struct KktSpec {
  int stages = 15;
  int vars_per_stage = 4;     ///< x, y, z, psi of one arm (8 for two)
  int ineq_per_stage = 12;    ///< collision-style rows (4 obstacles x 3 gripper points)
  int eq_per_stage = 0;       ///< distance-keeping rows
  bool velocity_rows = true;  ///< x_k - x_{k-1} within the speed bound (inequalities)
  double sigma_lo = 1e-8, sigma_hi = 1e8;  ///< barrier terms z/s, log-uniform in between
  double hessian_shift = 1.0;           ///< added to the Hessian's diagonal; negative: indefinite
  double delta_w = 0.0, delta_c = 0.0;  ///< Ipopt's regularisation
  unsigned seed = 1;

  int nx() const { return stages * vars_per_stage; }
  int nd() const { return stages * (ineq_per_stage + (velocity_rows ? vars_per_stage : 0)); }
  int nc() const { return stages * eq_per_stage; }
  /// The inertia Ipopt asks for: negative eigenvalues = number of constraints.
  int expected_negative() const { return nc() + nd(); }
};

/// Ipopt's augmented system (StdAugSystemSolver), unknowns [x | s | y_c | y_d]:
///   [ W + Sx + dw I   0            J_c^T    J_d^T  ]
///   [ 0               Ss + dw I    0        -I     ]
///   [ J_c             0            -dc I    0      ]
///   [ J_d             -I           0        -dc I  ]
/// with W banded by stage, every diagonal present (zero when the regularisation is), the
/// Hessian's and the barrier's diagonals as separate (duplicate) entries, as Ipopt passes them.
inline Triplets augmented_system(const KktSpec& s) {
  std::mt19937 rng(s.seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0),
      logsig(std::log(s.sigma_lo), std::log(s.sigma_hi));
  const int V = s.vars_per_stage, nx = s.nx(), nd = s.nd(), nc = s.nc();
  const int os = nx, oc = nx + nd, od = nx + nd + nc;
  Triplets t;
  t.n = nx + nd + nc + nd;
  for (int k = 0; k < s.stages; ++k)
    for (int i = 0; i < V; ++i) {
      const int r = k * V + i;
      t.add(r, r, 2.0 + s.hessian_shift + 0.5 * std::fabs(u(rng)));  // W's diagonal
      t.add(r, r, std::exp(logsig(rng)) + s.delta_w);                // Sx + dw
      for (int j = 0; j < i; ++j) t.add(r, k * V + j, 0.4 * u(rng));
      if (k > 0) t.add(r, r - V, -0.3 + 0.1 * u(rng));  // the velocity regularisation
    }
  int row = 0;
  auto stage_row = [&](int k, int offset, int index) {
    for (int i = 0; i < V; ++i) {
      const double g = u(rng);
      // Ipopt passes the lower triangle; some rows come from the upper one on purpose.
      if (index % 5 == 0)
        t.add(k * V + i, offset + index, g);
      else
        t.add(offset + index, k * V + i, g);
    }
  };
  for (int k = 0; k < s.stages; ++k) {
    for (int e = 0; e < s.eq_per_stage; ++e) stage_row(k, oc, k * s.eq_per_stage + e);
    for (int q = 0; q < s.ineq_per_stage; ++q) stage_row(k, od, row++);
    if (s.velocity_rows)
      for (int i = 0; i < V; ++i, ++row) {
        t.add(od + row, k * V + i, 1.0);
        if (k > 0) t.add(od + row, (k - 1) * V + i, -1.0);
      }
  }
  for (int i = 0; i < nd; ++i) {
    t.add(os + i, os + i, std::exp(logsig(rng)) + s.delta_w);  // Ss + dw
    t.add(od + i, os + i, -1.0);
    t.add(od + i, od + i, -s.delta_c);
  }
  for (int i = 0; i < nc; ++i) t.add(oc + i, oc + i, -s.delta_c);
  return t;
}

/// Negative eigenvalues of m, from the eigenvalues of D m D with D equilibrating the rows
/// (Sylvester: the same inertia, but eigenvalues that a 1e-8 .. 1e8 spread cannot hide), and
/// the smallest |eigenvalue| relative to the largest of that matrix (the reference's premise).
struct DenseInertia {
  int negative = 0;
  double relative_gap = 0.0;
};
inline DenseInertia dense_inertia(const Eigen::MatrixXd& m) {
  Eigen::VectorXd d(m.rows());
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    d[i] = 1.0 / std::sqrt(std::max(m.row(i).cwiseAbs().maxCoeff(), 1e-300));
  const Eigen::MatrixXd scaled = d.asDiagonal() * m * d.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(scaled, Eigen::EigenvaluesOnly);
  const Eigen::VectorXd ev = es.eigenvalues();
  DenseInertia out;
  for (Eigen::Index i = 0; i < ev.size(); ++i) out.negative += ev[i] < 0.0 ? 1 : 0;
  out.relative_gap = ev.cwiseAbs().minCoeff() / ev.cwiseAbs().maxCoeff();
  return out;
}

/// Normwise backward error of x for m x = b: |m x - b| / (|m| |x| + |b|), infinity norms.
inline double backward_error(const Eigen::MatrixXd& m, const Eigen::VectorXd& x,
                             const Eigen::VectorXd& b) {
  const double denominator =
      m.cwiseAbs().rowwise().sum().maxCoeff() * x.cwiseAbs().maxCoeff() + b.cwiseAbs().maxCoeff();
  return (m * x - b).cwiseAbs().maxCoeff() / denominator;
}

inline Eigen::VectorXd random_vector(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) b[i] = u(rng);
  return b;
}

/// What a factorization reported.
struct Factorization {
  int info = 0;      ///< INFO[0]
  int rank = 0;      ///< INFO[1] when singular
  int negative = 0;  ///< INFO[14]
  int calls = 0;     ///< MA27BD calls, counting Ipopt's reallocations
};

/// One matrix pattern driven through the MA27 entry points as Ipopt's Ma27TSolverInterface does:
/// MA27AD into a 2(2 NZ + 3 N + 1) IW, then IW = 5 x INFO[5] and A = max(NZ, 5 x INFO[4]) fresh
/// (uninitialised: filled with garbage here), MA27BD with a reallocation by 10x on -3 / -4, and
/// MA27CD per right-hand side with W of MAXFRT.
class Ma27Session {
 public:
  explicit Ma27Session(const Triplets& t) : n_(t.n), nz_(static_cast<int>(t.rows.size())) {
    for (int k = 0; k < nz_; ++k) {
      irn_.push_back(t.rows[k] + 1);  // Fortran indices
      icn_.push_back(t.cols[k] + 1);
    }
    ma27::initialize(icntl_, cntl_);
  }

  /// INFO[0] of the analysis.
  int analyse() {
    liw_ = 2 * (2 * nz_ + 3 * n_ + 1);
    iw_.assign(static_cast<std::size_t>(liw_), -7);
    ikeep_.assign(static_cast<std::size_t>(3 * n_), 0);
    std::vector<int> iw1(static_cast<std::size_t>(2 * n_));
    int iflag = 0;
    double ops = 0.0;
    ma27::analyse(&n_, &nz_, irn_.data(), icn_.data(), iw_.data(), &liw_, ikeep_.data(), iw1.data(),
                  &nsteps_, &iflag, icntl_, cntl_, info_, &ops);
    if (info_[0] != 0) return info_[0];
    liw_ = static_cast<int>(5.0 * info_[5]);
    la_ = std::max(nz_, static_cast<int>(5.0 * info_[4]));
    iw_.assign(static_cast<std::size_t>(liw_), -7);
    a_.assign(static_cast<std::size_t>(la_), -7.0);
    return 0;
  }

  Factorization factorize(const std::vector<double>& values, double pivtol = 1e-8) {
    Factorization f;
    for (f.calls = 1; f.calls <= 4; ++f.calls) {
      std::copy(values.begin(), values.end(), a_.begin());
      std::vector<int> iw1(static_cast<std::size_t>(2 * n_));
      cntl_[0] = pivtol;
      ma27::factorize(&n_, &nz_, irn_.data(), icn_.data(), a_.data(), &la_, iw_.data(), &liw_,
                      ikeep_.data(), &nsteps_, &maxfrt_, iw1.data(), icntl_, cntl_, info_);
      if (info_[0] != -3 && info_[0] != -4) break;
      liw_ = info_[0] == -3 ? 10 * info_[1] : 10 * liw_;
      la_ = info_[0] == -4 ? 10 * info_[1] : 10 * la_;
      iw_.assign(static_cast<std::size_t>(liw_), -7);
      a_.assign(static_cast<std::size_t>(la_), -7.0);
    }
    f.info = info_[0];
    f.rank = info_[1];
    f.negative = info_[14];
    return f;
  }

  Eigen::VectorXd solve(Eigen::VectorXd rhs) {
    std::vector<double> w(static_cast<std::size_t>(std::max(maxfrt_, 1)));
    std::vector<int> iw1(static_cast<std::size_t>(std::max(nsteps_, 1)));
    ma27::solve(&n_, a_.data(), &la_, iw_.data(), &liw_, w.data(), &maxfrt_, rhs.data(), iw1.data(),
                &nsteps_, icntl_, cntl_);
    return rhs;
  }

  // The arrays themselves, for the tests that hand the solver foreign state.
  std::vector<int>& iw() { return iw_; }
  std::vector<double>& a() { return a_; }
  std::vector<int>& ikeep() { return ikeep_; }
  int liw() const { return liw_; }
  int la() const { return la_; }

 private:
  int n_, nz_;
  std::vector<int> irn_, icn_, iw_, ikeep_;
  std::vector<double> a_;
  int liw_ = 0, la_ = 0, nsteps_ = 0, maxfrt_ = 0;
  int icntl_[30] = {};
  double cntl_[5] = {};
  int info_[20] = {};
};

/// Ipopt's inertia correction (IpPDPerturbationHandler, simplified): factorize with dw = dc = 0;
/// when singular add dc, when the inertia is wrong raise dw (1e-4, then x8) until the matrix
/// has as many negative eigenvalues as constraints.
struct Correction {
  Factorization last;
  KktSpec spec;  ///< the spec with the regularisation that was accepted
  int factorizations = 0;
  bool accepted = false;
};
inline Correction correct_inertia(KktSpec spec, Ma27Session& session) {
  Correction c;
  spec.delta_w = spec.delta_c = 0.0;
  for (c.factorizations = 1; c.factorizations <= 40; ++c.factorizations) {
    c.last = session.factorize(augmented_system(spec).values);
    if (c.last.info == 0 && c.last.negative == spec.expected_negative()) {
      c.accepted = true;
      break;
    }
    if (c.last.info == 3 && spec.delta_c == 0.0)
      spec.delta_c = 1e-8;
    else
      spec.delta_w = spec.delta_w == 0.0 ? 1e-4 : 8.0 * spec.delta_w;
  }
  c.spec = spec;
  return c;
}

}  // namespace narrate::kkt::testing
