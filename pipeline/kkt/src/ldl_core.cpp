#include "ldl_core.hpp"

#include <amd.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace narrate::kkt::core {

namespace {

// Both triangles of a pattern without its diagonal, in compressed columns with sorted,
// distinct row indices (what AMD takes without copying it again).
struct Adjacency {
  std::vector<int> p, i;
};

// Entries whose value is zero are left out when `values` is given.
Adjacency adjacency(int n, const int* rows, const int* cols, const double* values, int nz,
                    int base) {
  auto in_range = [&](int r, int c) { return r != c && r >= 0 && c >= 0 && r < n && c < n; };
  Adjacency a;
  a.p.assign(static_cast<std::size_t>(n) + 1, 0);
  for (int k = 0; k < nz; ++k) {
    const int r = rows[k] - base, c = cols[k] - base;
    if (!in_range(r, c) || (values && values[k] == 0.0)) continue;
    ++a.p[r + 1];
    ++a.p[c + 1];
  }
  for (int j = 0; j < n; ++j) a.p[j + 1] += a.p[j];
  // AMD takes no null pointer, even for a diagonal matrix.
  a.i.resize(static_cast<std::size_t>(std::max(a.p[n], 1)));
  std::vector<int> next(a.p.begin(), a.p.end() - 1);
  for (int k = 0; k < nz; ++k) {
    const int r = rows[k] - base, c = cols[k] - base;
    if (!in_range(r, c) || (values && values[k] == 0.0)) continue;
    a.i[next[c]++] = r;
    a.i[next[r]++] = c;
  }
  // Sort each (short) column and drop duplicates, compacting in place.
  int out = 0;
  for (int j = 0, begin = 0; j < n; ++j) {
    const int end = a.p[j + 1];
    std::sort(a.i.begin() + begin, a.i.begin() + end);
    a.p[j] = out;
    for (int q = begin; q < end; ++q)
      if (q == begin || a.i[q] != a.i[q - 1]) a.i[out++] = a.i[q];
    begin = end;
  }
  a.p[n] = out;
  return a;
}

// Places AMD's order, holding back each delayed node until one of its neighbours is placed.
class DelayedPlacement {
 public:
  DelayedPlacement(int n, const Adjacency& a, const char* delay, int* perm, int* iperm)
      : a_(a), delay_(delay), perm_(perm), iperm_(iperm), state_(static_cast<std::size_t>(n), 0) {}

  void offer(int v) {
    if (state_[v] != kFree) return;  // placed, or waiting for a neighbour to place it
    if (delay_ && delay_[v] && !has_placed_neighbour(v)) {
      state_[v] = kWaiting;
      return;
    }
    place(v);
  }
  /// Nodes still waiting have no neighbour at all (a singular matrix): they go last.
  void finish() {
    for (std::size_t v = 0; v < state_.size(); ++v)
      if (state_[v] == kWaiting) put(static_cast<int>(v));
  }

 private:
  static constexpr char kFree = 0, kWaiting = 1, kPlaced = 2;

  bool has_placed_neighbour(int v) const {
    for (int q = a_.p[v]; q < a_.p[v + 1]; ++q)
      if (state_[a_.i[q]] == kPlaced) return true;
    return false;
  }
  void put(int v) {
    perm_[position_] = v;
    iperm_[v] = position_++;
    state_[v] = kPlaced;
  }
  // v, then the waiting nodes it releases (right after it), depth first.
  void place(int v) {
    stack_.assign(1, v);
    while (!stack_.empty()) {
      const int u = stack_.back();
      stack_.pop_back();
      if (state_[u] == kPlaced) continue;
      put(u);
      for (int q = a_.p[u]; q < a_.p[u + 1]; ++q)
        if (state_[a_.i[q]] == kWaiting) stack_.push_back(a_.i[q]);
    }
  }

  const Adjacency& a_;
  const char* delay_;
  int* perm_;
  int* iperm_;
  std::vector<char> state_;
  std::vector<int> stack_;
  int position_ = 0;
};

}  // namespace

bool amd(int n, const int* rows, const int* cols, int nz, int base, int* order) {
  const Adjacency a = adjacency(n, rows, cols, nullptr, nz, base);
  const int status = amd_order(n, a.p.data(), a.i.data(), order, nullptr, nullptr);
  return status == AMD_OK || status == AMD_OK_BUT_JUMBLED;
}

void delay_zero_pivots(int n, const int* rows, const int* cols, const double* values, int nz,
                       int base, const char* delay, const int* order, int* perm, int* iperm) {
  const Adjacency a = adjacency(n, rows, cols, values, nz, base);
  DelayedPlacement placement(n, a, delay, perm, iperm);
  for (int q = 0; q < n; ++q) placement.offer(order[q]);
  placement.finish();
}

void permuted_upper(int n, const int* rows, const int* cols, int nz, int base, const int* iperm,
                    int* ap, int* ai, int* map, int* work) {
  std::fill(work, work + n, 0);
  for (int k = 0; k < nz; ++k) {
    const int r = rows[k] - base, c = cols[k] - base;
    if (r < 0 || c < 0 || r >= n || c >= n) continue;
    ++work[std::max(iperm[r], iperm[c])];
  }
  ap[0] = 0;
  for (int j = 0; j < n; ++j) ap[j + 1] = ap[j] + work[j];
  std::copy(ap, ap + n, work);
  for (int k = 0; k < nz; ++k) {
    const int r = rows[k] - base, c = cols[k] - base;
    if (r < 0 || c < 0 || r >= n || c >= n) {
      map[k] = -1;
      continue;
    }
    const int i = iperm[r], j = iperm[c];
    const int col = std::max(i, j);
    const int p = work[col]++;
    ai[p] = std::min(i, j);
    map[k] = p;
  }
}

void column_counts(int n, const int* ap, const int* ai, int* parent, int* counts, int* lp,
                   int* flag) {
  for (int k = 0; k < n; ++k) {
    parent[k] = -1;
    flag[k] = k;
    counts[k] = 0;
    for (int p = ap[k]; p < ap[k + 1]; ++p) {
      // Row k of L is the path from each i in column k of A up the tree to k.
      for (int i = ai[p]; i < k && flag[i] != k; i = parent[i]) {
        if (parent[i] == -1) parent[i] = k;
        ++counts[i];
        flag[i] = k;
      }
    }
  }
  lp[0] = 0;
  for (int k = 0; k < n; ++k) lp[k + 1] = lp[k] + counts[k];
}

void row_patterns(int n, const int* ap, const int* ai, const int* parent, const int* lp, int* li,
                  int* rp, int* ri, int* at, int* flag, int* stack, int* filled) {
  rp[0] = 0;
  std::fill(filled, filled + n, 0);
  for (int k = 0; k < n; ++k) {
    flag[k] = k;
    int top = n;
    for (int p = ap[k]; p < ap[k + 1]; ++p) {
      int i = ai[p], len = 0;
      for (; flag[i] != k; i = parent[i]) {
        stack[len++] = i;
        flag[i] = k;
      }
      while (len > 0) stack[--top] = stack[--len];  // this path, ancestors last
    }
    int q = rp[k];
    for (; top < n; ++top, ++q) {
      const int i = stack[top];
      ri[q] = i;
      at[q] = lp[i] + filled[i]++;
      li[at[q]] = k;
    }
    rp[k + 1] = q;
  }
}

Inertia numeric(int n, const int* ap, const int* ai, const double* ax, const int* lp, const int* li,
                const int* rp, const int* ri, const int* at, double* lx, double* d, double* y,
                double pivot_tolerance) {
  Inertia inertia;
  std::fill(y, y + n, 0.0);
  for (int k = 0; k < n; ++k) {
    for (int p = ap[k]; p < ap[k + 1]; ++p) y[ai[p]] += ax[p];  // duplicates add up
    double dk = y[k];
    double magnitude = std::fabs(dk);
    y[k] = 0.0;
    for (int q = rp[k]; q < rp[k + 1]; ++q) {
      const int i = ri[q], end = at[q];
      const double yi = y[i];
      y[i] = 0.0;
      for (int p = lp[i]; p < end; ++p) y[li[p]] -= lx[p] * yi;
      const double lki = yi / d[i];
      dk -= lki * yi;
      magnitude += std::fabs(lki * yi);
      lx[end] = lki;
    }
    if (!(std::fabs(dk) > pivot_tolerance * magnitude) || !std::isfinite(dk)) {
      ++inertia.zero;
      // Keep going with a small pivot so the remaining pivots stay countable; the caller
      // treats the factorization as singular.
      dk = std::isfinite(dk)
               ? std::copysign(std::max(pivot_tolerance * magnitude, 1e-300), dk == 0.0 ? 1.0 : dk)
               : 1.0;
    } else if (dk > 0.0) {
      ++inertia.positive;
    } else {
      ++inertia.negative;
    }
    d[k] = dk;
  }
  return inertia;
}

void solve(int n, const int* lp, const int* li, const double* lx, const double* d, double* x) {
  for (int j = 0; j < n; ++j) {
    const double xj = x[j];
    for (int p = lp[j]; p < lp[j + 1]; ++p) x[li[p]] -= lx[p] * xj;
  }
  for (int j = 0; j < n; ++j) x[j] /= d[j];
  for (int j = n - 1; j >= 0; --j) {
    double xj = x[j];
    for (int p = lp[j]; p < lp[j + 1]; ++p) xj -= lx[p] * x[li[p]];
    x[j] = xj;
  }
}

}  // namespace narrate::kkt::core
