#pragma once
// A dense symmetric factorisation behind the MA27 calling convention, so that Ipopt (the
// Newton engine) can use it through its HSL loader (HSLLoader.h, LSL_setMA27) instead of
// MUMPS. The centring Hessian is dense, so a sparse multifrontal solver buys nothing, and
// MUMPS 5.5 costs ~50 us per call in its driver whatever the size (docs/PERFORMANCE.md).
//
// Factorisation: LAPACK Cholesky (dpotrf) when the matrix is positive definite (the
// centring Hessian always is, in exact arithmetic), otherwise Bunch-Kaufman LDL^T (dsytrf),
// whose block-diagonal D gives the inertia Ipopt's inertia correction needs (Sylvester).
//
// Storage (the MA27 workspaces, owned by Ipopt): A[0, nz) holds the triplet values Ipopt
// writes, A[nz, nz + n^2) the dense factor (column-major, lower triangle); IW[0] = nz,
// IW[1] = the method (0 Cholesky, 1 Bunch-Kaufman), IW[2] = n, IW[3, 3 + n) the pivots.
#include <optional>

#include <Eigen/Core>

namespace helisynth::detail {

using fortran_int = int;  // Ipopt's FORTRAN_INTEGER_TYPE (checked where Ipopt is included)

/// Makes Ipopt's `linear_solver ma27` use the functions below (process-wide, idempotent:
/// Ipopt keeps one set of MA27 function pointers per process).
void register_dense_linear_solver();

// The MA27 entry points (1-based triplets, duplicates summed, either triangle), as
// HSLLoader.h declares them. Documented behaviour we honour: INFO(1) = 0 success, 1 an index
// out of range (analysis), -3 / -4 IW / A too small with INFO(2) the size needed, 3 singular
// with INFO(2) the rank; INFO(5) / INFO(6) the A / IW sizes the factorisation needs;
// INFO(15) the number of negative eigenvalues.
void dense_ma27id(fortran_int* icntl, double* cntl);
void dense_ma27ad(fortran_int* n, fortran_int* nz, const fortran_int* irn, const fortran_int* icn, fortran_int* iw,
                  fortran_int* liw, fortran_int* ikeep, fortran_int* iw1, fortran_int* nsteps, fortran_int* iflag,
                  fortran_int* icntl, double* cntl, fortran_int* info, double* ops);
void dense_ma27bd(fortran_int* n, fortran_int* nz, const fortran_int* irn, const fortran_int* icn, double* a,
                  fortran_int* la, fortran_int* iw, fortran_int* liw, fortran_int* ikeep, fortran_int* nsteps,
                  fortran_int* maxfrt, fortran_int* iw1, fortran_int* icntl, double* cntl, fortran_int* info);
void dense_ma27cd(fortran_int* n, double* a, fortran_int* la, fortran_int* iw, fortran_int* liw, double* w,
                  fortran_int* maxfrt, double* rhs, fortran_int* iw1, fortran_int* nsteps, fortran_int* icntl,
                  double* cntl);

}  // namespace helisynth::detail
