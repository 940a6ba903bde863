// MA27-compatible entry points over the LDL^T of ldl_core, registered with Ipopt's
// LSL_setMA27. Everything lives in the caller's arrays, as with MA27 itself:
//   IKEEP (3n): [order | inverse order | per node: 0, 1 delayed (zero diagonal), 2 analysed only]
//   IW: header, order, the pattern of L (column pointers and row indices, and per row its
//       columns with their positions); factorization work at the end
//   A:  the matrix values (first NZ, never overwritten), D, L, a stamp; work at the end
// Ipopt frees IW between analysis and factorization, so the factorization redoes the
// (cheap) symbolic step from IKEEP; later factorizations of the same order reuse it from IW.
// The header and the stamp tie IW and A to one factorization, so a solve on anything else
// fails loudly instead of returning its right-hand side.

#include <HSLLoader.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <mutex>
#include <string>
#include <vector>

#include "ldl_core.hpp"
#include "narrate/kkt/ipopt_ma27.hpp"
#include "narrate/kkt/ma27_interface.hpp"

namespace narrate::kkt {
namespace {

constexpr int kFactorized = 0x4E4B4B54;  // "NKKT": IW holds a factorization
constexpr int kAnalysed = 0x4E4B4B41;    // "NKKA": IW went through an analysis since
constexpr int kHeader = 12;
constexpr int kNotDelayed = 0, kDelayed = 1, kOrderPending = 2;  // IKEEP flags
constexpr std::int64_t kIntMax = std::numeric_limits<int>::max();

// Header fields of IW.
enum Field { kState, kN, kNz, kLnz, kRank, kNegative, kOrderStamp, kGeneration, kLiw, kLa, kCheck };

struct ThreadErrors {
  std::uint64_t count = 0;
  std::string last;
};
thread_local ThreadErrors t_errors;
std::atomic<std::uint32_t> g_generation{0};

void report(const std::string& what) {
  ++t_errors.count;
  t_errors.last = what;
  spdlog::error("KKT solver (Ipopt's ma27): {}", what);
}

// Integer work: parent, counts, flag, stack, work, ap (n + 1), ai, map.
std::int64_t int_work(int n, int nz) { return 5ll * n + (n + 1) + 2ll * nz; }
std::int64_t real_work(int n, int nz) { return static_cast<std::int64_t>(nz) + n; }
// Kept in IW: order (n), lp (n + 1), li (lnz), rp (n + 1), ri and at (lnz each).
std::int64_t liw_needed(int n, int nz, std::int64_t lnz) {
  return kHeader + 3ll * n + 2 + 3 * lnz + int_work(n, nz);
}
std::int64_t la_needed(int n, int nz, std::int64_t lnz) {
  return static_cast<std::int64_t>(nz) + n + lnz + 1 + real_work(n, nz);
}

// Identifies an order, so cached symbolic data is only reused for the order it was made for.
int order_stamp(int n, const int* perm) {
  std::uint32_t h = 2166136261u;
  for (int i = 0; i < n; ++i) h = (h ^ static_cast<std::uint32_t>(perm[i])) * 16777619u;
  return static_cast<int>(h & 0x7FFFFFFF);
}

int header_check(const int* iw) {
  std::uint32_t h = 2166136261u;
  for (int f = kState; f < kCheck; ++f) h = (h ^ static_cast<std::uint32_t>(iw[f])) * 16777619u;
  return static_cast<int>(h & 0x7FFFFFFF);
}

int clamp_int(std::int64_t v) { return static_cast<int>(std::min(v, kIntMax)); }

// Where the factorization's arrays lie in IW and A; the pattern of L once its size is known.
struct Layout {
  int* parent;
  int* counts;
  int* flag;
  int* stack;
  int* work;
  int* ap;
  int* ai;
  int* map;
  int* lp;
  int* li = nullptr;
  int* rp = nullptr;
  int* ri = nullptr;
  int* at = nullptr;
  double* ax;
  double* y;
  double* d;
  double* lx;

  Layout(int n, int nz, int* iw, std::int64_t liw, double* a, std::int64_t la) {
    parent = iw + (liw - int_work(n, nz));
    counts = parent + n;
    flag = counts + n;
    stack = flag + n;
    work = stack + n;
    ap = work + n;
    ai = ap + n + 1;
    map = ai + nz;
    lp = iw + kHeader + n;
    ax = a + (la - real_work(n, nz));
    y = ax + nz;
    d = a + nz;
    lx = d + n;
  }
  void place_pattern(int n) {
    const int lnz = lp[n];
    li = lp + n + 1;
    rp = li + lnz;
    ri = rp + n + 1;
    at = ri + lnz;
  }
};

// IKEEP as analyse() leaves it: flags 0..2 and an order with its inverse.
bool valid_order(int n, const int* ikeep) {
  const int* perm = ikeep;
  const int* iperm = ikeep + n;
  for (int i = 0; i < n; ++i) {
    const int f = ikeep[2 * n + i], p = perm[i];
    if (f < kNotDelayed || f > kOrderPending || p < 0 || p >= n || iperm[p] != i) return false;
  }
  return true;
}

// Marks in `zero` the diagonals that are absent or zero; false on a non-finite value.
bool scan_values(int n, int nz, const int* irn, const int* icn, const double* a, double* diag,
                 int* zero) {
  std::fill(diag, diag + n, 0.0);
  std::fill(zero, zero + n, 1);
  for (int k = 0; k < nz; ++k) {
    if (!std::isfinite(a[k])) return false;
    const int r = irn[k] - 1;
    if (r == icn[k] - 1 && r >= 0 && r < n) {
      diag[r] += a[k];
      zero[r] = 0;
    }
  }
  for (int i = 0; i < n; ++i) zero[i] = zero[i] || diag[i] == 0.0;
  return true;
}

// A delayed node is safe when a neighbour with a nonzero entry comes before it in the order.
// False when some delayed node has nonzero neighbours, but none before it. work: n ints.
bool delayed_nodes_safe(int n, int nz, const int* irn, const int* icn, const double* a,
                        const int* ikeep, int* work) {
  const int* iperm = ikeep + n;
  const int* flags = ikeep + 2 * n;
  // 0: no nonzero neighbour, 1: only later ones, 2: an earlier one.
  std::fill(work, work + n, 0);
  for (int k = 0; k < nz; ++k) {
    const int r = irn[k] - 1, c = icn[k] - 1;
    if (r == c || r < 0 || c < 0 || r >= n || c >= n || a[k] == 0.0) continue;
    auto see = [&](int v, int u) {
      if (flags[v] == kDelayed) work[v] = std::max(work[v], iperm[u] < iperm[v] ? 2 : 1);
    };
    see(r, c);
    see(c, r);
  }
  for (int i = 0; i < n; ++i)
    if (work[i] == 1) return false;
  return true;
}

// Moves the delayed nodes (and the zero diagonals in `zero`, when given) of IKEEP's order to
// right after their first neighbour with a nonzero entry; the order stays AMD's otherwise.
void delay_by_values(int n, int nz, const int* irn, const int* icn, const double* a,
                     const int* zero, int* ikeep) {
  const int* flags = ikeep + 2 * n;
  std::vector<char> delay(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) delay[i] = ((zero && zero[i]) || flags[i] == kDelayed) ? 1 : 0;
  const std::vector<int> base(ikeep, ikeep + n);
  core::delay_zero_pivots(n, irn, icn, a, nz, 1, delay.data(), base.data(), ikeep, ikeep + n);
  for (int i = 0; i < n; ++i) ikeep[2 * n + i] = delay[i] ? kDelayed : kNotDelayed;
}

// A new order when a zero diagonal is not delayed yet. Delays stay once set (harmless for a
// nonzero diagonal), so Ipopt's perturbations do not cause re-orders.
bool reorder_for_zero_diagonals(int n, int nz, const int* irn, const int* icn, const double* a,
                                const int* zero, int* ikeep) {
  const int* flags = ikeep + 2 * n;
  bool reorder = false;
  for (int i = 0; i < n && !reorder; ++i)
    reorder = flags[i] == kOrderPending || (zero[i] && flags[i] == kNotDelayed);
  if (reorder) delay_by_values(n, nz, irn, icn, a, zero, ikeep);
  return reorder;
}

void too_small(int* info, int code, std::int64_t needed) {
  info[0] = code;
  info[1] = clamp_int(needed * 2);
}

void fail(int* info, int code, const std::string& what) {
  info[0] = code;
  report(what);
}

void write_header(int n, int nz, std::int64_t lnz, const core::Inertia& inertia, int stamp,
                  std::int64_t liw, std::int64_t la, int* iw, double* a) {
  const std::uint32_t generation = (g_generation.fetch_add(1) + 1) & 0x7FFFFFFF;
  iw[kState] = kFactorized;
  iw[kN] = n;
  iw[kNz] = nz;
  iw[kLnz] = static_cast<int>(lnz);
  iw[kRank] = n - inertia.zero;
  iw[kNegative] = inertia.negative;
  iw[kOrderStamp] = stamp;
  iw[kGeneration] = static_cast<int>(generation);
  iw[kLiw] = clamp_int(liw);
  iw[kLa] = clamp_int(la);
  iw[kCheck] = header_check(iw);
  iw[kHeader - 1] = 0;
  a[nz + n + lnz] = static_cast<double>(generation);  // ties A to this header
}

// Why IW and A hold no usable factorization of size n, or "" when they do.
std::string foreign_state(int n, const double* a, std::int64_t la, const int* iw, std::int64_t liw,
                          int maxfrt) {
  if (liw < kHeader) return "IW has fewer than " + std::to_string(kHeader) + " entries";
  if (iw[kState] == kAnalysed)
    return "IW was analysed again after its factorization (stale work arrays)";
  if (iw[kState] != kFactorized || iw[kCheck] != header_check(iw))
    return "IW holds no factorization of this solver";
  if (iw[kN] != n)
    return "IW holds a factorization of size " + std::to_string(iw[kN]) + ", solve of size " +
           std::to_string(n);
  const int nz = iw[kNz];
  const std::int64_t lnz = iw[kLnz];
  if (liw < liw_needed(n, nz, lnz) || la < la_needed(n, nz, lnz))
    return "IW or A is shorter than the factorization it claims to hold";
  if (maxfrt < n) return "W (MAXFRT " + std::to_string(maxfrt) + ") is shorter than N";
  if (a[nz + n + lnz] != static_cast<double>(iw[kGeneration]))
    return "A holds the factors of another factorization than IW";
  return "";
}

// Symbolic (when the order is new) and numeric factorization in IKEEP's order. False when the
// workspace is too small (INFO -3 / -4) or the factors too large.
bool factor_in_order(int n, int nz, const int* irn, const int* icn, const double* a,
                     std::int64_t liw, std::int64_t la, const int* ikeep, bool symbolic,
                     double cancellation, Layout& w, core::Inertia& inertia, int* info) {
  if (symbolic) {
    core::permuted_upper(n, irn, icn, nz, 1, ikeep + n, w.ap, w.ai, w.map, w.work);
    core::column_counts(n, w.ap, w.ai, w.parent, w.counts, w.lp, w.flag);
  }
  const std::int64_t l = w.lp[n];
  if (la_needed(n, nz, l) > kIntMax || liw_needed(n, nz, l) > kIntMax) {
    fail(info, ma27::kTooLarge,
         "the factors (" + std::to_string(l) + " entries) exceed 32-bit indices");
    return false;
  }
  if (liw < liw_needed(n, nz, l)) {
    too_small(info, -3, liw_needed(n, nz, l));
    return false;
  }
  if (la < la_needed(n, nz, l)) {
    too_small(info, -4, la_needed(n, nz, l));
    return false;
  }
  w.place_pattern(n);
  if (symbolic)
    core::row_patterns(n, w.ap, w.ai, w.parent, w.lp, w.li, w.rp, w.ri, w.at, w.flag, w.stack,
                       w.counts);
  std::fill(w.ax, w.ax + nz, 0.0);
  for (int k = 0; k < nz; ++k)
    if (w.map[k] >= 0) w.ax[w.map[k]] = a[k];
  inertia = core::numeric(n, w.ap, w.ai, w.ax, w.lp, w.li, w.rp, w.ri, w.at, w.lx, w.d, w.y,
                          cancellation);
  return true;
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

void analyse(int* N, int* NZ, const int* IRN, const int* ICN, int* IW, int* LIW, int* IKEEP,
             int* /*IW1*/, int* NSTEPS, int* /*IFLAG*/, int* /*ICNTL*/, double* /*CNTL*/, int* INFO,
             double* OPS) {
  const int n = *N, nz = *NZ;
  std::fill(INFO, INFO + 20, 0);
  *NSTEPS = 1;
  *OPS = 0.0;
  if (n < 1 || nz < 0) {
    INFO[0] = n < 1 ? -1 : -2;
    return;
  }
  if (*LIW >= kHeader) IW[kState] = kAnalysed;  // a factorization held there is stale now
  for (int k = 0; k < nz; ++k)
    if (IRN[k] < 1 || IRN[k] > n || ICN[k] < 1 || ICN[k] > n) INFO[0] = 1;  // ignored, as MA27
  // AMD on the pattern; the constraint rows (zero diagonals) are known from the values only,
  // so the first factorization moves them (kOrderPending).
  if (!core::amd(n, IRN, ICN, nz, 1, IKEEP)) {
    fail(INFO, kOrderingFailed, "AMD could not order a matrix of size " + std::to_string(n));
    return;
  }
  for (int i = 0; i < n; ++i) IKEEP[n + IKEEP[i]] = i;
  std::fill(IKEEP + 2 * n, IKEEP + 3 * n, kOrderPending);
  // Size of L for this order, to report the workspace Ipopt should allocate.
  std::vector<int> ap(static_cast<std::size_t>(n) + 1), ai(static_cast<std::size_t>(nz)),
      map(static_cast<std::size_t>(nz)), w(static_cast<std::size_t>(n)),
      parent(static_cast<std::size_t>(n)), lnz(static_cast<std::size_t>(n)),
      lp(static_cast<std::size_t>(n) + 1);
  core::permuted_upper(n, IRN, ICN, nz, 1, IKEEP + n, ap.data(), ai.data(), map.data(), w.data());
  core::column_counts(n, ap.data(), ai.data(), parent.data(), lnz.data(), lp.data(), w.data());
  const std::int64_t l = lp[n];
  double ops = 0.0;
  for (int k = 0; k < n; ++k) ops += static_cast<double>(lnz[k]) * lnz[k];
  *OPS = ops;
  // Room for the value-aware order of the first factorization, which moves constraint rows.
  const std::int64_t margin = l / 2 + n;
  INFO[4] = clamp_int(la_needed(n, nz, l + margin));
  INFO[5] = clamp_int(liw_needed(n, nz, l + margin));
}

void factorize(int* N, int* NZ, const int* IRN, const int* ICN, double* A, int* LA, int* IW,
               int* LIW, int* IKEEP, int* /*NSTEPS*/, int* MAXFRT, int* /*IW1*/, int* /*ICNTL*/,
               double* CNTL, int* INFO) {
  const int n = *N, nz = *NZ;
  std::fill(INFO, INFO + 20, 0);
  *MAXFRT = std::max(n, 1);
  if (n < 1 || nz < 0) {
    INFO[0] = n < 1 ? -1 : -2;
    return;
  }
  const std::int64_t liw = *LIW, la = *LA;
  // Work regions sit at the ends of IW and A; check they fit before touching anything.
  if (liw < liw_needed(n, nz, 0)) return too_small(INFO, -3, liw_needed(n, nz, 0));
  if (la < la_needed(n, nz, 0)) return too_small(INFO, -4, la_needed(n, nz, 0));
  // From here on IW holds no factorization until this one succeeds; whether its symbolic
  // part can be reused is decided from the old header.
  const bool had_symbolic = IW[kState] == kFactorized && IW[kCheck] == header_check(IW) &&
                            IW[kN] == n && IW[kNz] == nz && IW[kLiw] == clamp_int(liw) &&
                            IW[kLa] == clamp_int(la);
  IW[kState] = 0;
  if (!valid_order(n, IKEEP))
    return fail(INFO, kForeignOrder, "IKEEP holds no order of this solver's analysis");
  Layout w(n, nz, IW, liw, A, la);
  // y and stack are free scratch until the numeric step.
  if (!scan_values(n, nz, IRN, ICN, A, w.y, w.stack))
    return fail(INFO, kNonFiniteEntry, "the matrix has a NaN or infinite entry");
  const bool reorder = reorder_for_zero_diagonals(n, nz, IRN, ICN, A, w.stack, IKEEP);

  // The permuted pattern, the tree and the pattern of L depend only on the order: kept in IW
  // between calls.
  const int* perm = IKEEP;
  const bool symbolic = reorder || !had_symbolic || IW[kOrderStamp] != order_stamp(n, perm);
  // CNTL[0] is MA27's threshold for *choosing* pivots (Ipopt: 1e-8 .. 1e-4); with a static
  // order the meaningful test is loss of digits, a much smaller relative number.
  const double cancellation = std::min(std::max(CNTL[0], 0.0), 1.0) * 1e-6;
  core::Inertia inertia;
  if (!factor_in_order(n, nz, IRN, ICN, A, liw, la, IKEEP, symbolic, cancellation, w, inertia,
                       INFO))
    return;
  // A delayed row whose earlier neighbours' entries are all zero now (a Jacobian entry that
  // vanished) has a zero pivot: it is moved after a neighbour with a nonzero entry, once.
  if (inertia.zero > 0 && !delayed_nodes_safe(n, nz, IRN, ICN, A, IKEEP, w.flag)) {
    delay_by_values(n, nz, IRN, ICN, A, nullptr, IKEEP);
    if (!factor_in_order(n, nz, IRN, ICN, A, liw, la, IKEEP, true, cancellation, w, inertia, INFO))
      return;
  }
  const int stamp = order_stamp(n, perm);
  const std::int64_t l = w.lp[n];
  std::copy(perm, perm + n, IW + kHeader);
  write_header(n, nz, l, inertia, stamp, liw, la, IW, A);
  INFO[8] = clamp_int(l + n);
  INFO[9] = clamp_int(l + 2ll * n + 1);
  INFO[14] = inertia.negative;
  if (inertia.zero > 0) {
    INFO[0] = 3;  // rank deficient: Ipopt perturbs the matrix and factorizes again
    INFO[1] = n - inertia.zero;
  }
}

void solve(int* N, double* A, int* LA, int* IW, int* LIW, double* W, int* MAXFRT, double* RHS,
           int* /*IW1*/, int* /*NSTEPS*/, int* /*ICNTL*/, double* /*CNTL*/) {
  const int n = *N;
  if (n < 1) return;
  const std::string why = foreign_state(n, A, *LA, IW, *LIW, *MAXFRT);
  if (!why.empty()) {
    std::fill(RHS, RHS + n, std::numeric_limits<double>::quiet_NaN());
    report("solve refused: " + why + "; the right-hand side is set to NaN");
    return;
  }
  const int nz = IW[kNz];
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
  std::call_once(
      once, [] { LSL_setMA27(&ma27::analyse, &ma27::factorize, &ma27::solve, &ma27::initialize); });
}

std::uint64_t unrecoverable_errors() { return t_errors.count; }
std::string last_unrecoverable_error() { return t_errors.last; }

}  // namespace narrate::kkt
