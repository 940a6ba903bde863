// The KKT solver through the MA27 entry points Ipopt calls, driven with Ipopt's calling
// protocol (analysis, reallocation, factorization with inertia, solve) on barrier-scaled,
// nonconvex augmented systems of MPC horizons, against dense references; and foreign or stale
// work arrays, which must fail loudly.

#include <gtest/gtest.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>

#include <memory>

#include "kkt/ma27_session.hpp"
#include "narrate/kkt/ipopt_ma27.hpp"

namespace narrate::kkt {
namespace {

using testing::augmented_system;
using testing::backward_error;
using testing::dense_inertia;
using testing::KktSpec;
using testing::Ma27Session;
using testing::random_vector;
using testing::Triplets;

// Factorizes and solves one system; the caller asserts on what it returns.
struct Outcome {
  testing::Factorization f;
  int dense_negative = 0;
  double dense_gap = 0.0;
  double backward = 1.0;  ///< of the solution of a random right-hand side
};
Outcome factorize_and_solve(const Triplets& t, unsigned seed) {
  Ma27Session s(t);
  Outcome o;
  if (s.analyse() != 0) return o;
  o.f = s.factorize(t.values);
  const Eigen::MatrixXd m = t.dense();
  const auto inertia = dense_inertia(m);
  o.dense_negative = inertia.negative;
  o.dense_gap = inertia.relative_gap;
  if (o.f.info == 0) {
    const Eigen::VectorXd b = random_vector(t.n, seed);
    o.backward = backward_error(m, s.solve(b), b);
  }
  return o;
}

TEST(Ma27, BarrierScaledKktSolvesWithTheDenseInertia) {
  // Barrier terms spanning 1e-8 .. 1e8 (iterates near convergence), one and two arms,
  // collision rows, velocity rows and distance-keeping equalities with zero diagonals.
  for (unsigned seed = 1; seed <= 12; ++seed) {
    KktSpec spec;
    spec.seed = seed;
    spec.vars_per_stage = seed % 2 ? 4 : 8;
    spec.ineq_per_stage = seed % 2 ? 12 : 15;
    spec.eq_per_stage = seed % 3 == 0 ? 0 : 1;
    spec.delta_c = seed % 4 == 0 ? 1e-8 : 0.0;
    const Triplets t = augmented_system(spec);
    const Outcome o = factorize_and_solve(t, seed);
    ASSERT_GT(o.dense_gap, 1e-15) << "premise: the reference inertia is resolved, seed " << seed;
    ASSERT_EQ(o.f.info, 0) << "seed " << seed;
    EXPECT_EQ(o.f.negative, spec.expected_negative()) << "seed " << seed;
    EXPECT_EQ(o.f.negative, o.dense_negative) << "seed " << seed;
    EXPECT_LT(o.backward, 1e-13) << "seed " << seed;
  }
}

TEST(Ma27, IndefiniteHessianShowsInItsInertia) {
  // A nonconvex stage (negative curvature): more negative pivots than constraints, exactly as
  // many as the dense matrix has negative eigenvalues, or "singular" when digits were lost.
  int exact = 0;
  for (unsigned seed = 1; seed <= 12; ++seed) {
    KktSpec spec;
    spec.seed = seed;
    spec.hessian_shift = -3.5;
    spec.sigma_hi = 1e-3;  // inactive bounds and constraints: W's curvature is not masked
    spec.eq_per_stage = 1;
    spec.delta_c = 1e-8;
    const Outcome o = factorize_and_solve(augmented_system(spec), seed);
    ASSERT_GT(o.dense_gap, 1e-15) << "premise, seed " << seed;
    ASSERT_GT(o.dense_negative, spec.expected_negative()) << "premise: indefinite, seed " << seed;
    ASSERT_TRUE(o.f.info == 0 || o.f.info == 3) << "seed " << seed << ": " << o.f.info;
    if (o.f.info == 0) {
      EXPECT_EQ(o.f.negative, o.dense_negative) << "seed " << seed;
      // Static 1x1 pivots on an indefinite matrix grow; Ipopt never solves with this inertia
      // (it regularises first), so only a loose bound applies.
      EXPECT_LT(o.backward, 1e-7) << "seed " << seed;
      ++exact;
    }
  }
  EXPECT_GE(exact, 10);  // singular is the exception, not the answer
}

TEST(Ma27, IpoptsRegularisationFindsTheRightInertia) {
  // Ipopt's inertia correction on a nonconvex system: dw grows until the inertia is the one a
  // descent direction needs; then the regularised system solves to working accuracy and the
  // dense matrix agrees with the inertia reported.
  for (unsigned seed = 1; seed <= 8; ++seed) {
    KktSpec spec;
    spec.seed = seed;
    spec.hessian_shift = -3.5;
    spec.sigma_hi = 1e-3;
    spec.eq_per_stage = seed % 2;
    const Triplets pattern = augmented_system(spec);
    Ma27Session s(pattern);
    ASSERT_EQ(s.analyse(), 0);
    const testing::Correction c = testing::correct_inertia(spec, s);
    ASSERT_TRUE(c.accepted) << "seed " << seed << " after " << c.factorizations;
    EXPECT_GT(c.spec.delta_w, 0.0) << "premise: the Hessian needed regularising, seed " << seed;
    const Triplets t = augmented_system(c.spec);
    const Eigen::MatrixXd m = t.dense();
    EXPECT_EQ(dense_inertia(m).negative, spec.expected_negative()) << "seed " << seed;
    const Eigen::VectorXd b = random_vector(t.n, seed);
    EXPECT_LT(backward_error(m, s.solve(b), b), 1e-12) << "seed " << seed;
  }
}

TEST(Ma27, DependentEqualitiesAreSingularUntilIpoptAddsDeltaC) {
  // Two equality rows with the same Jacobian row and zero diagonals: singular; with Ipopt's
  // dc = 1e-8 it factorizes with the right inertia.
  Triplets t;
  t.n = 6;
  for (int i = 0; i < 4; ++i) t.add(i, i, 2.0);
  for (int r : {4, 5}) {
    t.add(r, 0, 1.0);
    t.add(r, 1, -1.0);
    t.add(r, r, 0.0);
  }
  Ma27Session s(t);
  ASSERT_EQ(s.analyse(), 0);
  const auto singular = s.factorize(t.values);
  EXPECT_EQ(singular.info, 3);
  EXPECT_EQ(singular.rank, 5);
  std::vector<double> regularised = t.values;
  for (std::size_t k = 0; k < t.rows.size(); ++k)
    if (t.rows[k] == t.cols[k] && t.rows[k] >= 4) regularised[k] = -1e-8;
  const auto ok = s.factorize(regularised);
  ASSERT_EQ(ok.info, 0);
  EXPECT_EQ(ok.negative, 2);
}

TEST(Ma27, ConstraintRowsWithoutDiagonalEntriesComeAfterTheirVariables) {
  // [I J^T; J 0] with no diagonal entry at all for the constraint rows (not even a zero).
  Triplets t;
  t.n = 6;
  for (int i = 0; i < 4; ++i) t.add(i, i, 2.0);
  t.add(4, 0, 1.0);
  t.add(4, 1, 1.0);
  t.add(5, 2, 1.0);
  t.add(5, 3, -1.0);
  const Outcome o = factorize_and_solve(t, 3);
  ASSERT_EQ(o.f.info, 0);
  EXPECT_EQ(o.f.negative, 2);
  EXPECT_LT(o.backward, 1e-15);
}

TEST(Ma27, ZeroJacobianEntriesDoNotReleaseAConstraintRow) {
  // An equality row (zero diagonal, of low degree: AMD wants it early) whose Jacobian entries
  // are structurally there but zero for one of its variables at this iterate (a
  // distance-keeping equality of arms at the same height): eliminated right after that
  // variable its pivot would be zero. Both variables, and the entries changing between
  // factorizations of one pattern.
  for (int zero_on : {0, 1}) {
    Triplets t;
    t.n = 7;
    for (int i = 0; i < 6; ++i) t.add(i, i, 2.0);
    for (int j : {2, 3, 4}) t.add(j, 0, 0.1);  // x0 and x1 of higher degree than the row
    for (int j : {3, 4, 5}) t.add(j, 1, 0.1);
    const std::size_t first = t.values.size();
    t.add(6, 0, zero_on == 0 ? 0.0 : 1.0);
    t.add(6, 1, zero_on == 1 ? 0.0 : -1.0);
    t.add(6, 6, 0.0);
    Ma27Session s(t);
    ASSERT_EQ(s.analyse(), 0);
    const auto f = s.factorize(t.values);
    EXPECT_EQ(f.info, 0) << "zero entry on variable " << zero_on;
    EXPECT_EQ(f.negative, 1);
    std::vector<double> swapped = t.values;  // now the other entry is the zero one
    swapped[first] = zero_on == 0 ? 1.0 : 0.0;
    swapped[first + 1] = zero_on == 0 ? 0.0 : -1.0;
    const auto g = s.factorize(swapped);
    EXPECT_EQ(g.info, 0) << "after the entries changed, first zero on variable " << zero_on;
    EXPECT_EQ(g.negative, 1);
  }
}

TEST(Ma27, SingularMatricesAreRankDeficient) {
  Triplets t;  // rows 0 and 1 equal
  t.n = 3;
  t.add(0, 0, 1.0);
  t.add(1, 1, 1.0);
  t.add(1, 0, 1.0);
  t.add(2, 2, 3.0);
  EXPECT_EQ(factorize_and_solve(t, 1).f.info, 3);
  Triplets z;  // an isolated zero diagonal
  z.n = 2;
  z.add(0, 0, 1.0);
  z.add(1, 1, 0.0);
  const Outcome o = factorize_and_solve(z, 1);
  EXPECT_EQ(o.f.info, 3);
  EXPECT_EQ(o.f.rank, 1);
}

TEST(Ma27, RefactorizesNewValuesAndNewZeroDiagonals) {
  // Ipopt refactorizes the same pattern every iteration; values move by orders of magnitude
  // and a diagonal that was nonzero at the first factorization may become zero later.
  KktSpec spec;
  spec.eq_per_stage = 1;
  spec.delta_c = 1e-6;  // constraint diagonals nonzero at first: not delayed by the first order
  Ma27Session s(augmented_system(spec));
  ASSERT_EQ(s.analyse(), 0);
  for (int round = 0; round < 6; ++round) {
    spec.seed = 40 + round;
    spec.sigma_lo = round < 3 ? 1e-2 : 1e-8;
    spec.delta_c = round < 3 ? 1e-6 : 0.0;  // now zero: the order must change
    const Triplets t = augmented_system(spec);
    const auto f = s.factorize(t.values);
    ASSERT_EQ(f.info, 0) << "round " << round;
    EXPECT_EQ(f.negative, spec.expected_negative()) << "round " << round;
    const Eigen::VectorXd b = random_vector(t.n, 100 + round);
    EXPECT_LT(backward_error(t.dense(), s.solve(b), b), 1e-13) << "round " << round;
  }
}

TEST(Ma27, WorkspaceTooSmallAsksForMoreAndIpoptsReallocationWorks) {
  const Triplets t = augmented_system(KktSpec{});
  Ma27Session s(t);
  ASSERT_EQ(s.analyse(), 0);
  // Shrink what Ipopt allocated: the session reallocates as Ipopt does and succeeds.
  int n = t.n, nz = static_cast<int>(t.rows.size());
  std::vector<int> irn, icn;
  for (std::size_t k = 0; k < t.rows.size(); ++k) {
    irn.push_back(t.rows[k] + 1);
    icn.push_back(t.cols[k] + 1);
  }
  int icntl[30], info[20], nsteps = 1, maxfrt = 0;
  double cntl[5];
  ma27::initialize(icntl, cntl);
  std::vector<int> iw1(2 * n), tiny_iw(10);
  int small = 10, la = s.la();
  std::vector<double> a(t.values.begin(), t.values.end());
  a.resize(la);
  ma27::factorize(&n, &nz, irn.data(), icn.data(), a.data(), &la, tiny_iw.data(), &small,
                  s.ikeep().data(), &nsteps, &maxfrt, iw1.data(), icntl, cntl, info);
  EXPECT_EQ(info[0], -3);
  EXPECT_GT(info[1], small);
  int liw = s.liw(), small_la = nz + 1;
  std::vector<double> tiny_a(t.values.begin(), t.values.end());
  tiny_a.resize(small_la);
  ma27::factorize(&n, &nz, irn.data(), icn.data(), tiny_a.data(), &small_la, s.iw().data(), &liw,
                  s.ikeep().data(), &nsteps, &maxfrt, iw1.data(), icntl, cntl, info);
  EXPECT_EQ(info[0], -4);
  EXPECT_GT(info[1], small_la);
  const auto f = s.factorize(t.values);
  EXPECT_EQ(f.info, 0);
  EXPECT_EQ(f.calls, 1);  // Ipopt's 5x of what the analysis asked for is enough
}

// ---------------------------------------------------------------------------------------------
// Foreign state: MA27's solve has no error output, so it must not answer from arrays it did
// not fill. It logs, sets the right-hand side to NaN (Ipopt's step fails) and counts an error.

class Ma27Foreign : public ::testing::Test {
 protected:
  void SetUp() override {
    sink_ = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(16);
    previous_ = spdlog::default_logger();
    spdlog::set_default_logger(std::make_shared<spdlog::logger>("test", sink_));
  }
  void TearDown() override { spdlog::set_default_logger(previous_); }
  std::string logged() const {
    std::string all;
    for (const auto& line : sink_->last_formatted()) all += line;
    return all;
  }
  static bool all_nan(const Eigen::VectorXd& v) { return v.array().isNaN().all(); }

  std::shared_ptr<spdlog::sinks::ringbuffer_sink_mt> sink_;
  std::shared_ptr<spdlog::logger> previous_;
  const Triplets t_ = augmented_system(KktSpec{});
  const Eigen::VectorXd b_ = random_vector(t_.n, 5);
};

TEST_F(Ma27Foreign, SolveOnArraysItNeverFactorizedFails) {
  Ma27Session s(t_);
  ASSERT_EQ(s.analyse(), 0);  // IW and A as Ipopt allocates them: not factorized yet
  const auto before = unrecoverable_errors();
  EXPECT_TRUE(all_nan(s.solve(b_)));
  EXPECT_EQ(unrecoverable_errors(), before + 1);
  EXPECT_NE(last_unrecoverable_error().find("no factorization"), std::string::npos);
  EXPECT_NE(logged().find("solve refused"), std::string::npos) << logged();
}

TEST_F(Ma27Foreign, SolveAfterANewAnalysisFails) {
  Ma27Session s(t_);
  ASSERT_EQ(s.analyse(), 0);
  ASSERT_EQ(s.factorize(t_.values).info, 0);
  ASSERT_LT(backward_error(t_.dense(), s.solve(b_), b_), 1e-13);  // premise: it worked
  // A new analysis into the same IW (Ipopt would reallocate; a careless caller might not).
  int n = t_.n, nz = static_cast<int>(t_.rows.size()), liw = s.liw(), nsteps = 0, iflag = 0;
  int icntl[30], info[20];
  double cntl[5], ops;
  ma27::initialize(icntl, cntl);
  std::vector<int> irn, icn, ikeep(3 * n), iw1(2 * n);
  for (std::size_t k = 0; k < t_.rows.size(); ++k) {
    irn.push_back(t_.rows[k] + 1);
    icn.push_back(t_.cols[k] + 1);
  }
  ma27::analyse(&n, &nz, irn.data(), icn.data(), s.iw().data(), &liw, ikeep.data(), iw1.data(),
                &nsteps, &iflag, icntl, cntl, info, &ops);
  ASSERT_EQ(info[0], 0);
  const auto before = unrecoverable_errors();
  EXPECT_TRUE(all_nan(s.solve(b_)));
  EXPECT_EQ(unrecoverable_errors(), before + 1);
  EXPECT_NE(last_unrecoverable_error().find("stale"), std::string::npos);
}

TEST_F(Ma27Foreign, SolveWithAnotherFactorizationsFactorsFails) {
  Ma27Session first(t_), second(t_);
  ASSERT_EQ(first.analyse(), 0);
  ASSERT_EQ(second.analyse(), 0);
  ASSERT_EQ(first.factorize(t_.values).info, 0);
  ASSERT_EQ(second.factorize(t_.values).info, 0);
  second.a() = first.a();  // A from the first, IW from the second
  const auto before = unrecoverable_errors();
  EXPECT_TRUE(all_nan(second.solve(b_)));
  EXPECT_EQ(unrecoverable_errors(), before + 1);
  EXPECT_NE(last_unrecoverable_error().find("another factorization"), std::string::npos);
}

TEST_F(Ma27Foreign, FactorizationWithAForeignOrderIsUnrecoverable) {
  Ma27Session s(t_);
  ASSERT_EQ(s.analyse(), 0);
  std::fill(s.ikeep().begin(), s.ikeep().end(), 3);  // not what analyse() writes
  const auto before = unrecoverable_errors();
  EXPECT_EQ(s.factorize(t_.values).info, ma27::kForeignOrder);
  EXPECT_EQ(unrecoverable_errors(), before + 1);
  EXPECT_TRUE(all_nan(s.solve(b_)));  // and nothing was left to solve with
}

TEST_F(Ma27Foreign, NonFiniteEntryIsUnrecoverable) {
  Ma27Session s(t_);
  ASSERT_EQ(s.analyse(), 0);
  ASSERT_EQ(s.factorize(t_.values).info, 0);
  std::vector<double> bad = t_.values;
  bad[7] = std::numeric_limits<double>::quiet_NaN();
  const auto before = unrecoverable_errors();
  EXPECT_EQ(s.factorize(bad).info, ma27::kNonFiniteEntry);
  EXPECT_EQ(unrecoverable_errors(), before + 1);
  EXPECT_NE(logged().find("NaN"), std::string::npos) << logged();
  EXPECT_TRUE(all_nan(s.solve(b_)));  // the earlier factorization is gone, not reused
}

}  // namespace
}  // namespace narrate::kkt
