// The KKT LDL^T against dense references: solutions, inertia, singularity, and the MA27
// calling protocol exactly as Ipopt drives it (analysis, reallocation, factorization, solve).

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "narrate/kkt/ma27_interface.hpp"
#include "narrate/kkt/sparse_ldl.hpp"

namespace narrate::kkt {
namespace {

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

// An interior-point KKT matrix [H + S, J^T; J, -D] with banded H (like an MPC horizon),
// D > 0 for inequalities and D = 0 for equalities; entries from both triangles, some split
// into duplicates.
Triplets kkt(int nv, int ni, int ne, unsigned seed, double h_shift = 1.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Triplets t;
  t.n = nv + ni + ne;
  for (int i = 0; i < nv; ++i) {
    t.add(i, i, 2.0 + h_shift + std::fabs(u(rng)));
    if (i + 1 < nv) t.add(i + 1, i, 0.5 * u(rng));
    if (i + 4 < nv) t.add(i, i + 4, 0.5 * u(rng));  // upper triangle on purpose
  }
  for (int r = 0; r < ni + ne; ++r) {
    const int row = nv + r;
    const int base = (r * 3) % std::max(1, nv - 4);
    for (int k = 0; k < 4; ++k) {
      const double v = u(rng);
      t.add(row, base + k, 0.5 * v);
      t.add(row, base + k, 0.5 * v);  // duplicate: summed
    }
    if (r < ni) t.add(row, row, -(1e-6 + std::fabs(u(rng))));
    else t.add(row, row, 0.0);  // equality: structurally present, numerically zero
  }
  return t;
}

Eigen::VectorXd random_rhs(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) b[i] = u(rng);
  return b;
}

int dense_negative_eigenvalues(const Eigen::MatrixXd& m) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(m);
  int neg = 0;
  for (int i = 0; i < m.rows(); ++i) neg += es.eigenvalues()[i] < 0.0 ? 1 : 0;
  return neg;
}

TEST(SparseLdl, SolvesQuasiDefiniteKktWithTheRightInertia) {
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const Triplets t = kkt(40, 50, 8, seed);
    SparseLdl ldl;
    ldl.analyze(t.n, t.rows, t.cols);
    const Inertia in = ldl.factorize(t.values);
    EXPECT_EQ(in.zero, 0) << seed;
    EXPECT_EQ(in.negative, 58) << seed;
    EXPECT_EQ(in.negative, dense_negative_eigenvalues(t.dense())) << seed;
    Eigen::VectorXd b = random_rhs(t.n, seed), x = b;
    ldl.solve({x.data(), static_cast<std::size_t>(x.size())});
    EXPECT_LT((t.dense() * x - b).norm(), 1e-9 * (1 + b.norm())) << seed;
  }
}

TEST(SparseLdl, RevealsAnIndefinitePrimalBlock) {
  // A negative shift makes H indefinite: more negative pivots than constraints.
  const Triplets t = kkt(30, 20, 0, 5, -4.0);
  SparseLdl ldl;
  ldl.analyze(t.n, t.rows, t.cols);
  const Inertia in = ldl.factorize(t.values);
  if (in.zero == 0) {
    EXPECT_EQ(in.negative, dense_negative_eigenvalues(t.dense()));
  }
  EXPECT_GT(in.negative + in.zero, 20);
}

TEST(SparseLdl, ReportsSingularMatrices) {
  Triplets t;
  t.n = 3;
  t.add(0, 0, 1.0);
  t.add(1, 1, 1.0);
  t.add(1, 0, 1.0);  // rows 0 and 1 equal: singular 2x2 block
  t.add(2, 2, 3.0);
  SparseLdl ldl;
  ldl.analyze(t.n, t.rows, t.cols);
  EXPECT_EQ(ldl.factorize(t.values).zero, 1);
  Triplets z;  // an isolated zero diagonal
  z.n = 2;
  z.add(0, 0, 1.0);
  z.add(1, 1, 0.0);
  ldl.analyze(z.n, z.rows, z.cols);
  EXPECT_EQ(ldl.factorize(z.values).zero, 1);
}

TEST(SparseLdl, EqualityRowsWithoutDiagonalAreOrderedAfterTheirVariables) {
  // [I J^T; J 0] with no diagonal entries at all for the constraint rows.
  Triplets t;
  t.n = 6;
  for (int i = 0; i < 4; ++i) t.add(i, i, 2.0);
  t.add(4, 0, 1.0);
  t.add(4, 1, 1.0);
  t.add(5, 2, 1.0);
  t.add(5, 3, -1.0);
  SparseLdl ldl;
  ldl.analyze(t.n, t.rows, t.cols);
  const Inertia in = ldl.factorize(t.values);
  EXPECT_EQ(in.zero, 0);
  EXPECT_EQ(in.negative, 2);
  Eigen::VectorXd b = random_rhs(6, 3), x = b;
  ldl.solve({x.data(), 6});
  EXPECT_LT((t.dense() * x - b).norm(), 1e-12);
}

TEST(SparseLdl, RefactorizesNewValuesOnTheSamePattern) {
  Triplets t = kkt(20, 10, 4, 9);
  SparseLdl ldl;
  ldl.analyze(t.n, t.rows, t.cols);
  for (int round = 0; round < 5; ++round) {
    for (auto& v : t.values) v *= (round % 2 ? 1.3 : 0.7);
    ASSERT_EQ(ldl.factorize(t.values).zero, 0);
    Eigen::VectorXd b = random_rhs(t.n, 100 + round), x = b;
    ldl.solve({x.data(), static_cast<std::size_t>(x.size())});
    EXPECT_LT((t.dense() * x - b).norm(), 1e-9 * (1 + b.norm()));
  }
}

// Drives the MA27 entry points the way Ipopt's Ma27TSolverInterface does.
TEST(Ma27Interface, IpoptProtocol) {
  const Triplets t = kkt(30, 40, 5, 17);
  int n = t.n, nz = static_cast<int>(t.rows.size());
  std::vector<int> irn(nz), icn(nz);
  for (int k = 0; k < nz; ++k) {
    irn[k] = t.rows[k] + 1;  // Fortran indices
    icn[k] = t.cols[k] + 1;
  }
  int icntl[30];
  double cntl[5];
  ma27::initialize(icntl, cntl);
  cntl[0] = 1e-8;
  int liw = 2 * (2 * nz + 3 * n + 1);
  std::vector<int> iw(liw), ikeep(3 * n), iw1(2 * n);
  int nsteps = 0, iflag = 0, info[20];
  double ops = 0.0;
  ma27::analyse(&n, &nz, irn.data(), icn.data(), iw.data(), &liw, ikeep.data(), iw1.data(),
                &nsteps, &iflag, icntl, cntl, info, &ops);
  ASSERT_EQ(info[0], 0);
  // Ipopt throws IW away and allocates what the analysis asked for (times a factor).
  liw = 5 * info[5];
  int la = 5 * info[4];
  iw.assign(liw, -7);
  std::vector<double> a(la, -7.0);
  std::copy(t.values.begin(), t.values.end(), a.begin());
  int maxfrt = 0;
  ma27::factorize(&n, &nz, irn.data(), icn.data(), a.data(), &la, iw.data(), &liw, ikeep.data(),
                  &nsteps, &maxfrt, iw1.data(), icntl, cntl, info);
  ASSERT_EQ(info[0], 0);
  EXPECT_EQ(info[14], 45);
  std::vector<double> w(maxfrt);
  std::vector<int> iw1s(nsteps);
  Eigen::VectorXd b = random_rhs(n, 4), x = b;
  ma27::solve(&n, a.data(), &la, iw.data(), &liw, w.data(), &maxfrt, x.data(), iw1s.data(),
              &nsteps, icntl, cntl);
  EXPECT_LT((t.dense() * x - b).norm(), 1e-9 * (1 + b.norm()));

  // Too little integer workspace: -3 and the size needed; then it works.
  int small = 10;
  std::vector<int> tiny(small);
  ma27::factorize(&n, &nz, irn.data(), icn.data(), a.data(), &la, tiny.data(), &small,
                  ikeep.data(), &nsteps, &maxfrt, iw1.data(), icntl, cntl, info);
  EXPECT_EQ(info[0], -3);
  EXPECT_GT(info[1], small);
  int small_la = nz + 1;
  std::vector<double> tiny_a(t.values.begin(), t.values.end());
  tiny_a.resize(small_la);
  ma27::factorize(&n, &nz, irn.data(), icn.data(), tiny_a.data(), &small_la, iw.data(), &liw,
                  ikeep.data(), &nsteps, &maxfrt, iw1.data(), icntl, cntl, info);
  EXPECT_EQ(info[0], -4);
}

TEST(Ma27Interface, SingularMatrixIsRankDeficient) {
  int n = 2, nz = 2;
  int irn[] = {1, 2}, icn[] = {1, 2};
  int icntl[30], info[20], ikeep[6], iw1[4], nsteps, iflag = 0, maxfrt;
  double cntl[5], ops;
  ma27::initialize(icntl, cntl);
  int liw = 100, la = 100;
  std::vector<int> iw(liw);
  std::vector<double> a(la);
  ma27::analyse(&n, &nz, irn, icn, iw.data(), &liw, ikeep, iw1, &nsteps, &iflag, icntl, cntl,
                info, &ops);
  a[0] = 1.0;
  a[1] = 0.0;
  ma27::factorize(&n, &nz, irn, icn, a.data(), &la, iw.data(), &liw, ikeep, &nsteps, &maxfrt,
                  iw1, icntl, cntl, info);
  EXPECT_EQ(info[0], 3);
  EXPECT_EQ(info[1], 1);
}

}  // namespace
}  // namespace narrate::kkt
