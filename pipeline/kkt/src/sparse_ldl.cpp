#include "narrate/kkt/sparse_ldl.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "ldl_core.hpp"

namespace narrate::kkt {

void SparseLdl::analyze(int n, std::span<const int> rows, std::span<const int> cols) {
  if (n < 0 || rows.size() != cols.size())
    throw std::invalid_argument("SparseLdl::analyze: bad pattern");
  n_ = n;
  rows_.assign(rows.begin(), rows.end());
  cols_.assign(cols.begin(), cols.end());
  zero_diag_.assign(static_cast<std::size_t>(n), 1);
  for (std::size_t k = 0; k < rows_.size(); ++k)
    if (rows_[k] == cols_[k] && rows_[k] >= 0 && rows_[k] < n) zero_diag_[rows_[k]] = 0;
  perm_.resize(static_cast<std::size_t>(n));
  iperm_.resize(static_cast<std::size_t>(n));
  core::minimum_degree(n, rows_.data(), cols_.data(), static_cast<int>(rows_.size()), 0,
                       zero_diag_.data(), perm_.data(), iperm_.data());
  ap_.resize(static_cast<std::size_t>(n) + 1);
  ai_.resize(rows_.size());
  map_.resize(rows_.size());
  flag_.resize(static_cast<std::size_t>(n));
  core::permuted_upper(n, rows_.data(), cols_.data(), static_cast<int>(rows_.size()), 0,
                       iperm_.data(), ap_.data(), ai_.data(), map_.data(), flag_.data());
  parent_.resize(static_cast<std::size_t>(n));
  lnz_.resize(static_cast<std::size_t>(n));
  lp_.resize(static_cast<std::size_t>(n) + 1);
  core::symbolic(n, ap_.data(), ai_.data(), parent_.data(), lnz_.data(), lp_.data(), flag_.data());
  li_.resize(static_cast<std::size_t>(lp_[n]));
  lx_.resize(static_cast<std::size_t>(lp_[n]));
  d_.resize(static_cast<std::size_t>(n));
  y_.resize(static_cast<std::size_t>(n));
  pattern_.resize(static_cast<std::size_t>(n));
  ax_.assign(rows_.size(), 0.0);
}

Inertia SparseLdl::factorize(std::span<const double> values, double pivot_tolerance) {
  if (values.size() != rows_.size())
    throw std::invalid_argument("SparseLdl::factorize: values do not match the pattern");
  // A zero diagonal must not be eliminated before its row has an entry from a neighbour.
  std::fill(y_.begin(), y_.end(), 0.0);
  for (std::size_t k = 0; k < values.size(); ++k)
    if (rows_[k] == cols_[k] && rows_[k] >= 0 && rows_[k] < n_) y_[rows_[k]] += values[k];
  // Delays stay once set (harmless for a nonzero diagonal): perturbations do not re-order.
  bool reorder = false;
  for (int i = 0; i < n_; ++i) {
    if (y_[i] == 0.0 && !zero_diag_[i]) {
      reorder = true;
      zero_diag_[i] = 1;
    }
  }
  if (reorder) {
    core::minimum_degree(n_, rows_.data(), cols_.data(), static_cast<int>(rows_.size()), 0,
                         zero_diag_.data(), perm_.data(), iperm_.data());
    core::permuted_upper(n_, rows_.data(), cols_.data(), static_cast<int>(rows_.size()), 0,
                         iperm_.data(), ap_.data(), ai_.data(), map_.data(), flag_.data());
    core::symbolic(n_, ap_.data(), ai_.data(), parent_.data(), lnz_.data(), lp_.data(),
                   flag_.data());
    li_.resize(static_cast<std::size_t>(lp_[n_]));
    lx_.resize(static_cast<std::size_t>(lp_[n_]));
  }
  std::fill(ax_.begin(), ax_.end(), 0.0);
  for (std::size_t k = 0; k < values.size(); ++k)
    if (map_[k] >= 0) ax_[static_cast<std::size_t>(map_[k])] = values[k];
  return core::numeric(n_, ap_.data(), ai_.data(), ax_.data(), lp_.data(), parent_.data(),
                       lnz_.data(), li_.data(), lx_.data(), d_.data(), y_.data(), pattern_.data(),
                       flag_.data(), pivot_tolerance);
}

void SparseLdl::solve(std::span<double> rhs) const {
  if (static_cast<int>(rhs.size()) != n_)
    throw std::invalid_argument("SparseLdl::solve: right-hand side of the wrong size");
  std::vector<double> x(static_cast<std::size_t>(n_));
  for (int i = 0; i < n_; ++i) x[i] = rhs[perm_[i]];
  core::solve(n_, lp_.data(), li_.data(), lx_.data(), d_.data(), x.data());
  for (int i = 0; i < n_; ++i) rhs[perm_[i]] = x[i];
}

}  // namespace narrate::kkt
