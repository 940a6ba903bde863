// MA27-compatible entry points over the LDL^T of ldl_core, registered with Ipopt's
// LSL_setMA27. Everything lives in the caller's arrays, as with MA27 itself:
//   IKEEP (3n): [order | inverse order | zero-diagonal flags the order was made for]
//   IW: header, order, column pointers and row indices of L; factorization work at the end
//   A:  the matrix values (first NZ, never overwritten), D, L; factorization work at the end
// Ipopt frees IW between analysis and factorization, so the factorization redoes the
// (cheap) symbolic step from IKEEP.

#include <HSLLoader.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <mutex>
#include <vector>

#include "ldl_core.hpp"
#include "narrate/kkt/ipopt_ma27.hpp"
#include "narrate/kkt/ma27_interface.hpp"

namespace narrate::kkt {
namespace {

using narrate::kkt::Inertia;

constexpr int kMagic = 0x4E4B4B54;  // "NKKT"
constexpr int kHeader = 12;
constexpr int kOrderPending = 2;  // IKEEP flag: no value-aware order made yet

// Integer work: iperm-free (IKEEP holds it), parent, lnz, flag, pattern, work, ap, ai, map.
std::int64_t int_work(int n, int nz) { return 5ll * n + (n + 1) + 2ll * nz; }
std::int64_t real_work(int n, int nz) { return static_cast<std::int64_t>(nz) + n; }
std::int64_t liw_needed(int n, int nz, std::int64_t lnz) {
  return kHeader + 2ll * n + 1 + lnz + int_work(n, nz);
}
std::int64_t la_needed(int n, int nz, std::int64_t lnz) {
  return static_cast<std::int64_t>(nz) + n + lnz + real_work(n, nz);
}

// Identifies an order, so cached symbolic data is only reused for the order it was made for.
int order_stamp(int n, const int* perm) {
  std::uint32_t h = 2166136261u;
  for (int i = 0; i < n; ++i) h = (h ^ static_cast<std::uint32_t>(perm[i])) * 16777619u;
  return static_cast<int>(h & 0x7FFFFFFF);
}

int clamp_int(std::int64_t v) {
  return static_cast<int>(std::min<std::int64_t>(v, 0x7FFFFFFF));
}


}  // namespace

namespace ma27 {

void initialize(int* icntl, double* cntl) {
  std::fill(icntl, icntl + 30, 0);
  cntl[0] = 1e-8;  // pivot tolerance (Ipopt overwrites it with ma27_pivtol)
  cntl[1] = 1.0;
  cntl[2] = 0.0;
  cntl[3] = 0.0;
  cntl[4] = 0.0;
}

void analyse(int* N, int* NZ, const int* IRN, const int* ICN, int* /*IW*/,
                               int* /*LIW*/, int* IKEEP, int* /*IW1*/, int* NSTEPS, int* /*IFLAG*/,
                               int* /*ICNTL*/, double* /*CNTL*/, int* INFO, double* OPS) {
  const int n = *N, nz = *NZ;
  std::fill(INFO, INFO + 20, 0);
  *NSTEPS = 1;
  *OPS = 0.0;
  if (n < 0 || nz < 0) {
    INFO[0] = -1;
    return;
  }
  for (int k = 0; k < nz; ++k)
    if (IRN[k] < 1 || IRN[k] > n || ICN[k] < 1 || ICN[k] > n) INFO[0] = 1;  // ignored, as MA27
  // The real order needs the values (which diagonals are zero), so it is made at the first
  // factorization; here the natural order only sizes the workspace (a re-order that needs
  // more asks Ipopt for it with -3 / -4).
  for (int i = 0; i < n; ++i) {
    IKEEP[i] = i;
    IKEEP[n + i] = i;
    IKEEP[2 * n + i] = kOrderPending;
  }
  // Size of L for this order, to report the workspace Ipopt should allocate.
  std::vector<int> ap(static_cast<std::size_t>(n) + 1), ai(static_cast<std::size_t>(nz)),
      map(static_cast<std::size_t>(nz)), w(static_cast<std::size_t>(n)),
      parent(static_cast<std::size_t>(n)), lnz(static_cast<std::size_t>(n)),
      lp(static_cast<std::size_t>(n) + 1);
  core::permuted_upper(n, IRN, ICN, nz, 1, IKEEP + n, ap.data(), ai.data(), map.data(), w.data());
  core::symbolic(n, ap.data(), ai.data(), parent.data(), lnz.data(), lp.data(), w.data());
  const std::int64_t l = lp[n];
  double ops = 0.0;
  for (int k = 0; k < n; ++k) ops += static_cast<double>(lnz[k]) * lnz[k];
  *OPS = ops;
  INFO[4] = clamp_int(la_needed(n, nz, l) + l);  // room for a re-order with more fill
  INFO[5] = clamp_int(liw_needed(n, nz, l) + l);
}

void factorize(int* N, int* NZ, const int* IRN, const int* ICN, double* A, int* LA, int* IW,
               int* LIW, int* IKEEP, int* /*NSTEPS*/, int* MAXFRT, int* /*IW1*/, int* /*ICNTL*/,
               double* CNTL, int* INFO) {
  const int n = *N, nz = *NZ;
  std::fill(INFO, INFO + 20, 0);
  *MAXFRT = std::max(n, 1);
  const std::int64_t liw = *LIW, la = *LA;
  // Work regions sit at the ends of IW and A; check they fit before touching anything.
  if (liw < liw_needed(n, nz, 0)) {
    INFO[0] = -3;
    INFO[1] = clamp_int(liw_needed(n, nz, 0) * 2);
    return;
  }
  if (la < la_needed(n, nz, 0)) {
    INFO[0] = -4;
    INFO[1] = clamp_int(la_needed(n, nz, 0) * 2);
    return;
  }
  int* iw_work = IW + (liw - int_work(n, nz));
  int* parent = iw_work;
  int* lnz = parent + n;
  int* flag = lnz + n;
  int* pattern = flag + n;
  int* w = pattern + n;
  int* ap = w + n;
  int* ai = ap + n + 1;
  int* map = ai + nz;
  double* ax = A + (la - real_work(n, nz));
  double* y = ax + nz;
  int* perm = IKEEP;
  int* iperm = IKEEP + n;
  int* lp = IW + kHeader + n;

  // Re-order when a diagonal is zero that the order does not delay. Delays stay once set
  // (harmless for a nonzero diagonal), so Ipopt's perturbations do not cause re-orders.
  // (y and pattern are free scratch until the numeric step.)
  std::fill(y, y + n, 0.0);
  std::fill(pattern, pattern + n, 0);
  for (int k = 0; k < nz; ++k) {
    const int r = IRN[k] - 1;
    if (r == ICN[k] - 1 && r >= 0 && r < n) {
      pattern[r] = 1;
      y[r] += A[k];
    }
  }
  bool reorder = false;
  for (int i = 0; i < n; ++i) {
    const bool zero = !pattern[i] || y[i] == 0.0;
    const int f = IKEEP[2 * n + i];
    reorder = reorder || f == kOrderPending || (zero && f == 0);
    pattern[i] = (zero || f == 1) ? 1 : 0;
  }
  if (reorder) {
    std::vector<char> delay(pattern, pattern + n);
    core::minimum_degree(n, IRN, ICN, nz, 1, delay.data(), perm, iperm);
    for (int i = 0; i < n; ++i) IKEEP[2 * n + i] = delay[i];
  }

  // The permuted pattern and the tree depend only on the order: kept in IW between calls.
  const int stamp = order_stamp(n, perm);
  const bool cached = !reorder && IW[0] == kMagic && IW[1] == n && IW[2] == nz &&
                      IW[6] == stamp && IW[8] == clamp_int(liw) && IW[9] == clamp_int(la);
  if (!cached) {
    IW[0] = 0;
    core::permuted_upper(n, IRN, ICN, nz, 1, iperm, ap, ai, map, w);
    core::symbolic(n, ap, ai, parent, lnz, lp, flag);
  }
  const std::int64_t l = lp[n];
  if (liw < liw_needed(n, nz, l)) {
    INFO[0] = -3;
    INFO[1] = clamp_int(liw_needed(n, nz, l) * 2);
    return;
  }
  if (la < la_needed(n, nz, l)) {
    INFO[0] = -4;
    INFO[1] = clamp_int(la_needed(n, nz, l) * 2);
    return;
  }
  std::fill(ax, ax + nz, 0.0);
  for (int k = 0; k < nz; ++k)
    if (map[k] >= 0) ax[map[k]] = A[k];
  int* li = lp + n + 1;
  double* d = A + nz;
  double* lx = d + n;
  // CNTL[0] is MA27's threshold for *choosing* pivots (Ipopt: 1e-8 .. 1e-4); with a static
  // order the meaningful test is loss of digits, a much smaller relative number.
  const double cancellation = std::min(std::max(CNTL[0], 0.0), 1.0) * 1e-6;
  const Inertia inertia =
      core::numeric(n, ap, ai, ax, lp, parent, lnz, li, lx, d, y, pattern, flag, cancellation);
  std::copy(perm, perm + n, IW + kHeader);
  IW[0] = kMagic;
  IW[1] = n;
  IW[2] = nz;
  IW[3] = static_cast<int>(l);
  IW[4] = n - inertia.zero;
  IW[5] = inertia.negative;
  IW[6] = stamp;
  IW[7] = 0;
  IW[8] = clamp_int(liw);
  IW[9] = clamp_int(la);
  INFO[8] = clamp_int(l + n);
  INFO[9] = clamp_int(l + 2ll * n + 1);
  INFO[14] = inertia.negative;
  if (inertia.zero > 0) {
    INFO[0] = 3;  // rank deficient: Ipopt perturbs the matrix and factorizes again
    INFO[1] = n - inertia.zero;
  }
}

void solve(int* N, double* A, int* /*LA*/, int* IW, int* /*LIW*/, double* W,
                               int* /*MAXFRT*/, double* RHS, int* /*IW1*/, int* /*NSTEPS*/,
                               int* /*ICNTL*/, double* /*CNTL*/) {
  const int n = *N;
  if (IW[0] != kMagic || IW[1] != n) return;  // not factorized by us: leave RHS untouched
  const int nz = IW[2];
  const int* perm = IW + kHeader;
  const int* lp = perm + n;
  const int* li = lp + n + 1;
  const double* d = A + nz;
  const double* lx = d + n;
  for (int i = 0; i < n; ++i) W[i] = RHS[perm[i]];
  core::solve(n, lp, li, lx, d, W);
  for (int i = 0; i < n; ++i) RHS[perm[i]] = W[i];
}

}  // namespace ma27

void install_ipopt_ma27() {
  static std::once_flag once;
  std::call_once(once, [] {
    LSL_setMA27(&ma27::analyse, &ma27::factorize, &ma27::solve, &ma27::initialize);
  });
}

}  // namespace narrate::kkt
