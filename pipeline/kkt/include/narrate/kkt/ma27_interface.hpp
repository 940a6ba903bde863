#pragma once
// MA27-compatible entry points (the HSL MA27 calling convention: Fortran-style pointers,
// 1-based indices, all state in the caller's arrays) over this project's sparse LDL^T (an
// AMD order, 1x1 pivots, the inertia read off D). Ipopt calls them as its "ma27" once
// install_ipopt_ma27() has registered them.

namespace narrate::kkt::ma27 {

/// INFO[0] codes beyond MA27's own (0 ok, 1 index out of range ignored, 3 singular, -1 N < 1,
/// -2 NZ < 0, -3 / -4 IW / A too small with the size needed in INFO[1]). Ipopt cannot recover
/// from any of these: it stops with an error in the step computation.
inline constexpr int kNonFiniteEntry = -21;  ///< a matrix value is NaN or infinite
inline constexpr int kForeignOrder = -22;    ///< IKEEP holds no order made by analyse()
inline constexpr int kTooLarge = -23;        ///< the factors would not fit 32-bit indices
inline constexpr int kOrderingFailed = -24;  ///< AMD could not order the pattern

/// Defaults of the controls (ICNTL[30], CNTL[5]); CNTL[0] is the pivot tolerance.
void initialize(int* icntl, double* cntl);
/// Analysis: an order (into IKEEP, 3n) and workspace sizes INFO[4] (LA), INFO[5] (LIW).
void analyse(int* n, int* nz, const int* irn, const int* icn, int* iw, int* liw, int* ikeep,
             int* iw1, int* nsteps, int* iflag, int* icntl, double* cntl, int* info, double* ops);
/// Factorization of the values in A[0, nz). INFO[0]: 0 ok, 3 singular (INFO[1] = rank),
/// -3 / -4 IW / A too small (INFO[1] = size needed), or one of the codes above.
/// INFO[14]: negative eigenvalues.
void factorize(int* n, int* nz, const int* irn, const int* icn, double* a, int* la, int* iw,
               int* liw, int* ikeep, int* nsteps, int* maxfrt, int* iw1, int* icntl, double* cntl,
               int* info);
/// Solves with the factorization in A and IW; rhs is overwritten with the solution. MA27's
/// solve has no error output: on work arrays this solver did not fill (or that a later
/// analysis made stale) it logs the reason, sets rhs to NaN (so Ipopt's step fails) and counts
/// an unrecoverable error (ipopt_ma27.hpp).
void solve(int* n, double* a, int* la, int* iw, int* liw, double* w, int* maxfrt, double* rhs,
           int* iw1, int* nsteps, int* icntl, double* cntl);

}  // namespace narrate::kkt::ma27
