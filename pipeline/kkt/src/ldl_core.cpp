#include "ldl_core.hpp"

#include <algorithm>
#include <cstdint>
#include <cmath>
#include <limits>
#include <vector>

namespace narrate::kkt::core {

namespace {

// The elimination graph as one bit row per node: eliminating v ORs v's row into each
// neighbour's row, so the update is a few machine words per neighbour (KKT systems of an
// MPC horizon have a few hundred to a few thousand rows).
struct BitGraph {
  int n, words;
  std::vector<std::uint64_t> bits;
  BitGraph(int nodes) : n(nodes), words((nodes + 63) / 64), bits(static_cast<std::size_t>(nodes) * words, 0) {}
  std::uint64_t* row(int v) { return &bits[static_cast<std::size_t>(v) * words]; }
  void set(int a, int b) { row(a)[b >> 6] |= 1ull << (b & 63); }
  void clear(int a, int b) { row(a)[b >> 6] &= ~(1ull << (b & 63)); }
  int degree(int v) {
    int d = 0;
    const std::uint64_t* r = row(v);
    for (int w = 0; w < words; ++w) d += __builtin_popcountll(r[w]);
    return d;
  }
};

}  // namespace

void minimum_degree(int n, const int* rows, const int* cols, int nz, int base, const char* delay,
                    int* perm, int* iperm) {
  BitGraph g(n);
  for (int k = 0; k < nz; ++k) {
    const int r = rows[k] - base, c = cols[k] - base;
    if (r == c || r < 0 || c < 0 || r >= n || c >= n) continue;
    g.set(r, c);
    g.set(c, r);
  }
  std::vector<int> degree(static_cast<std::size_t>(n)), nbrs;
  std::vector<char> done(static_cast<std::size_t>(n), 0), touched(static_cast<std::size_t>(n), 0);
  for (int v = 0; v < n; ++v) degree[v] = g.degree(v);
  for (int step = 0; step < n; ++step) {
    // The eligible node of least degree (ties: lowest index, for a deterministic order).
    int best = -1, fallback = -1, best_deg = n + 1, fallback_deg = n + 1;
    for (int v = 0; v < n; ++v) {
      if (done[v]) continue;
      const int deg = degree[v];
      if (deg < fallback_deg) {
        fallback = v;
        fallback_deg = deg;
      }
      if (deg < best_deg && (!(delay && delay[v]) || touched[v])) {
        best = v;
        best_deg = deg;
      }
    }
    const int v = best >= 0 ? best : fallback;  // only delayed, isolated nodes left: singular
    perm[step] = v;
    iperm[v] = step;
    done[v] = 1;
    // Eliminating v joins its neighbours into a clique.
    nbrs.clear();
    std::uint64_t* rv = g.row(v);
    for (int w = 0; w < g.words; ++w)
      for (std::uint64_t b = rv[w]; b; b &= b - 1) nbrs.push_back(w * 64 + __builtin_ctzll(b));
    for (int u : nbrs) {
      std::uint64_t* ru = g.row(u);
      for (int w = 0; w < g.words; ++w) ru[w] |= rv[w];
      g.clear(u, u);
      g.clear(u, v);
      touched[u] = 1;
      degree[u] = g.degree(u);
    }
    std::fill(rv, rv + g.words, 0);
  }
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

void symbolic(int n, const int* ap, const int* ai, int* parent, int* lnz, int* lp, int* flag) {
  for (int k = 0; k < n; ++k) {
    parent[k] = -1;
    flag[k] = k;
    lnz[k] = 0;
    for (int p = ap[k]; p < ap[k + 1]; ++p) {
      // Row k of L is the path from each i in column k of A up the tree to k.
      for (int i = ai[p]; i < k && flag[i] != k; i = parent[i]) {
        if (parent[i] == -1) parent[i] = k;
        ++lnz[i];
        flag[i] = k;
      }
    }
  }
  lp[0] = 0;
  for (int k = 0; k < n; ++k) lp[k + 1] = lp[k] + lnz[k];
}

Inertia numeric(int n, const int* ap, const int* ai, const double* ax, const int* lp,
                const int* parent, int* lnz, int* li, double* lx, double* d, double* y,
                int* pattern, int* flag, double pivot_tolerance) {
  Inertia inertia;
  for (int k = 0; k < n; ++k) {
    y[k] = 0.0;
    int top = n;
    flag[k] = k;
    lnz[k] = 0;
    for (int p = ap[k]; p < ap[k + 1]; ++p) {
      int i = ai[p];
      y[i] += ax[p];  // duplicates add up
      int len = 0;
      for (; flag[i] != k; i = parent[i]) {
        pattern[len++] = i;
        flag[i] = k;
      }
      while (len > 0) pattern[--top] = pattern[--len];
    }
    double dk = y[k];
    double magnitude = std::fabs(dk);
    y[k] = 0.0;
    for (; top < n; ++top) {
      const int i = pattern[top];
      const double yi = y[i];
      y[i] = 0.0;
      const int end = lp[i] + lnz[i];
      for (int p = lp[i]; p < end; ++p) y[li[p]] -= lx[p] * yi;
      const double lki = yi / d[i];
      dk -= lki * yi;
      magnitude += std::fabs(lki * yi);
      li[end] = k;
      lx[end] = lki;
      ++lnz[i];
    }
    if (!(std::fabs(dk) > pivot_tolerance * magnitude) || !std::isfinite(dk)) {
      ++inertia.zero;
      // Keep going with a small pivot so the remaining pivots stay countable; the caller
      // treats the factorization as singular.
      dk = std::isfinite(dk) ? std::copysign(std::max(pivot_tolerance * magnitude, 1e-300),
                                             dk == 0.0 ? 1.0 : dk)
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
