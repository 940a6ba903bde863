#pragma once
// The KKT solver's former ordering, kept as the benchmark's reference against SuiteSparse's
// AMD (narrate_bench_mpc prints both on the MPC's own KKT matrices): a minimum-degree order on
// a bit-matrix elimination graph, O(n^2), in which a zero diagonal (a constraint row) is
// eligible only once one of its neighbours is eliminated.

#include <cstdint>
#include <vector>

namespace narrate::kkt::reference {

// The elimination graph as one bit row per node: eliminating v ORs v's row into each
// neighbour's row, so the update is a few machine words per neighbour (KKT systems of an
// MPC horizon have a few hundred to a few thousand rows).
struct BitGraph {
  int n, words;
  std::vector<std::uint64_t> bits;
  BitGraph(int nodes)
      : n(nodes), words((nodes + 63) / 64), bits(static_cast<std::size_t>(nodes) * words, 0) {}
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

inline void minimum_degree(int n, const int* rows, const int* cols, int nz, int base,
                           const char* delay, int* perm, int* iperm) {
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

}  // namespace narrate::kkt::reference
