#pragma once
// Figures over samples, as the benchmarks and the run results report them.

#include <algorithm>
#include <cstddef>
#include <vector>

namespace narrate {

/// The q-quantile of `v` (0 <= q <= 1) by nearest rank: the sample at index round(q (n - 1)) of
/// the sorted values; 0 for no samples.
inline double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
  return v[std::min(i, v.size() - 1)];
}

}  // namespace narrate
