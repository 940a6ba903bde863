#pragma once
// MA27-compatible entry points (the HSL MA27 calling convention: Fortran-style pointers,
// 1-based indices, all state in the caller's arrays) over SparseLdl's algorithm. Ipopt calls
// them as its "ma27" once install_ipopt_ma27() has registered them.

namespace narrate::kkt::ma27 {

/// Defaults of the controls (ICNTL[30], CNTL[5]); CNTL[0] is the pivot tolerance.
void initialize(int* icntl, double* cntl);
/// Analysis: order (into IKEEP, 3n) and workspace sizes INFO[4] (LA), INFO[5] (LIW).
void analyse(int* n, int* nz, const int* irn, const int* icn, int* iw, int* liw, int* ikeep,
             int* iw1, int* nsteps, int* iflag, int* icntl, double* cntl, int* info, double* ops);
/// Factorization of the values in A[0, nz). INFO[0]: 0 ok, 3 singular (INFO[1] = rank),
/// -3 / -4 IW / A too small (INFO[1] = size needed). INFO[14]: negative eigenvalues.
void factorize(int* n, int* nz, const int* irn, const int* icn, double* a, int* la, int* iw,
               int* liw, int* ikeep, int* nsteps, int* maxfrt, int* iw1, int* icntl,
               double* cntl, int* info);
/// Solves with the factorization in A and IW; rhs is overwritten with the solution.
void solve(int* n, double* a, int* la, int* iw, int* liw, double* w, int* maxfrt, double* rhs,
           int* iw1, int* nsteps, int* icntl, double* cntl);

}  // namespace narrate::kkt::ma27
