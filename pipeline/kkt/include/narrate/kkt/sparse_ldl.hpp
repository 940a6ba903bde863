#pragma once
// Sparse LDL^T of a symmetric (possibly indefinite) matrix with a fill-reducing static order,
// 1x1 pivots and the inertia read off D. Meant for the quasi-definite KKT matrices of an
// interior-point method, where this is stable for any order once the primal block is made
// positive definite (which the interior-point method's inertia correction does).

#include <cstdint>
#include <span>
#include <vector>

namespace narrate::kkt {

/// Result of a numeric factorization.
struct Inertia {
  int positive = 0;
  int negative = 0;
  int zero = 0;  ///< pivots below the tolerance (the matrix is treated as singular)
};

/// A matrix pattern analysed once, factorized for many value sets.
class SparseLdl {
 public:
  /// Entries (rows[k], cols[k]), 0-based, from either triangle; duplicates are summed.
  void analyze(int n, std::span<const int> rows, std::span<const int> cols);
  /// Values in the order of the analysed entries. A pivot d_k with
  /// |d_k| <= pivot_tolerance * max |a_ik| (original column k) counts as zero.
  Inertia factorize(std::span<const double> values, double pivot_tolerance = 1e-12);
  /// Solves A x = b in place (after a factorization without zero pivots).
  void solve(std::span<double> rhs) const;

  int size() const { return n_; }
  std::int64_t factor_nonzeros() const { return static_cast<std::int64_t>(li_.size()); }
  const std::vector<int>& order() const { return perm_; }

 private:
  int n_ = 0;
  std::vector<int> rows_, cols_;
  std::vector<int> perm_, iperm_;
  std::vector<char> zero_diag_;
  std::vector<int> ap_, ai_, map_;  // permuted upper CSC; map_: entry -> position in ax
  std::vector<int> lp_, li_, parent_, lnz_, flag_, pattern_;
  std::vector<double> ax_, lx_, d_, y_;
};

}  // namespace narrate::kkt
