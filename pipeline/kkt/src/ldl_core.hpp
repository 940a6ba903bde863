#pragma once
// Internal: the array-based steps of the factorization, shared by SparseLdl and the
// stateless MA27 entry points (which must keep everything in caller-provided arrays).

#include "narrate/kkt/sparse_ldl.hpp"

namespace narrate::kkt::core {

/// Minimum-degree elimination order of the pattern's graph. A node marked in `delay` (a zero
/// diagonal) is eligible only once one of its neighbours is eliminated, so it is never the
/// first pivot of its row. perm[position] = node, iperm[node] = position. `base` is 0 or 1.
void minimum_degree(int n, const int* rows, const int* cols, int nz, int base, const char* delay,
                    int* perm, int* iperm);

/// Upper triangle of P A P^T in compressed columns: ap (n + 1), ai (nz); map[k] is entry k's
/// position in ai, or -1 when it is out of range. work: n ints.
void permuted_upper(int n, const int* rows, const int* cols, int nz, int base, const int* iperm,
                    int* ap, int* ai, int* map, int* work);

/// Elimination tree and column pointers of L. flag, lnz: n ints of work; lp: n + 1.
void symbolic(int n, const int* ap, const int* ai, int* parent, int* lnz, int* lp, int* flag);

/// Up-looking numeric LDL^T. A pivot that cancelled to |d_k| <= pivot_tolerance * (|a_kk| +
/// sum |l_ki y_i|) counts as zero: tiny pivots are fine in a quasi-definite KKT matrix (an
/// active inequality's -1/sigma), lost digits are not. Work: y, pattern, flag, lnz (n each).
Inertia numeric(int n, const int* ap, const int* ai, const double* ax, const int* lp,
                const int* parent, int* lnz, int* li, double* lx, double* d, double* y,
                int* pattern, int* flag, double pivot_tolerance);

/// Solves L D L^T x = b in place (b and x in elimination order).
void solve(int n, const int* lp, const int* li, const double* lx, const double* d, double* x);

}  // namespace narrate::kkt::core
