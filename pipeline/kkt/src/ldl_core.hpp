#pragma once
// Internal: the array-based steps of the sparse LDL^T behind the MA27 entry points (which keep
// everything in caller-provided arrays). Meant for the quasi-definite KKT matrices of an
// interior-point method, where 1x1 pivots in a static order are stable once the primal block
// is made positive definite (which Ipopt's inertia correction does).

namespace narrate::kkt::core {

/// Signs of the pivots of a numeric factorization.
struct Inertia {
  int positive = 0;
  int negative = 0;
  int zero = 0;  ///< pivots below the tolerance (the matrix is treated as singular)
};

/// Fill-reducing order of the pattern by SuiteSparse's AMD: order[position] = node. `base` is 0
/// or 1; entries out of range and the diagonal are ignored. False when AMD fails (memory).
bool amd(int n, const int* rows, const int* cols, int nz, int base, int* order);

/// `order` with every node marked in `delay` (a zero diagonal: a constraint row) that comes
/// before all of its neighbours moved to right after the first of them, so it is never the
/// first pivot of its row: perm[position] = node, iperm[node] = position. With `values`, only
/// nonzero entries make neighbours (a zero Jacobian entry would leave the pivot zero). A
/// delayed node with no neighbour at all (a singular matrix) goes last.
void delay_zero_pivots(int n, const int* rows, const int* cols, const double* values, int nz,
                       int base, const char* delay, const int* order, int* perm, int* iperm);

/// Upper triangle of P A P^T in compressed columns: ap (n + 1), ai (nz); map[k] is entry k's
/// position in ai, or -1 when it is out of range. work: n ints.
void permuted_upper(int n, const int* rows, const int* cols, int nz, int base, const int* iperm,
                    int* ap, int* ai, int* map, int* work);

/// Elimination tree (parent) and column pointers of L (lp, n + 1). counts, flag: n ints of work.
void column_counts(int n, const int* ap, const int* ai, int* parent, int* counts, int* lp,
                   int* flag);

/// The pattern of L: row indices per column (li, lp[n] entries) and, per row k, the columns of
/// its entries in an order where each comes after its descendants in the tree (rp, n + 1; ri),
/// with the position of each entry in li (at). Computed once per order, so the numeric
/// factorization only computes. flag, stack, filled: n ints of work.
void row_patterns(int n, const int* ap, const int* ai, const int* parent, const int* lp, int* li,
                  int* rp, int* ri, int* at, int* flag, int* stack, int* filled);

/// Up-looking numeric LDL^T over the pattern of row_patterns(). A pivot that cancelled to
/// |d_k| <= pivot_tolerance * (|a_kk| + sum |l_ki y_i|) counts as zero: tiny pivots are fine in
/// a quasi-definite KKT matrix (an active inequality's -1/sigma), lost digits are not.
/// Work: y (n).
Inertia numeric(int n, const int* ap, const int* ai, const double* ax, const int* lp, const int* li,
                const int* rp, const int* ri, const int* at, double* lx, double* d, double* y,
                double pivot_tolerance);

/// Solves L D L^T x = b in place (b and x in elimination order).
void solve(int n, const int* lp, const int* li, const double* lx, const double* d, double* x);

}  // namespace narrate::kkt::core
