#pragma once
// Internal: the dense kernels of the primal-dual phase 1 (primal_dual.cpp) on small blocks, by
// BLAS and LAPACK (OpenBLAS's, already linked for dense_solve.cpp). Why not Eigen there: its
// products run at the compile's SSE2 width, OpenBLAS picks the machine's widest kernels at run
// time (on the polytopic benchmark's 32 x 32 blocks the products went from a quarter of the
// solve to a tenth). LAPACK's eigensolvers are slower than Eigen's at that size (measured:
// dsyevd, dsyevr), so primal_dual.cpp keeps Eigen's. Only the primal-dual path calls these, so
// the barrier path's answers do not change. Matrices are column-major; the triangular and
// Cholesky ones square.
#include <Eigen/Dense>

namespace helisynth::detail::dense {

/// C = alpha op(A) op(B) + beta C (C is resized when beta == 0).
void gemm(bool ta, bool tb, double alpha, const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double beta,
          Eigen::MatrixXd& C);
/// L = the lower Cholesky factor of A (its strict upper triangle zeroed); false when A is not
/// positive definite.
bool cholesky(const Eigen::MatrixXd& A, Eigen::MatrixXd& L);
/// B = L^-1 B (left, trans = false) or L^-T B (left, trans = true), B L^-1 / B L^-T (right).
void trsm(bool left, bool trans, const Eigen::MatrixXd& L, Eigen::MatrixXd& B);
/// B = L B (left, trans = false), L^T B, B L, B L^T likewise.
void trmm(bool left, bool trans, const Eigen::MatrixXd& L, Eigen::MatrixXd& B);
/// A^-1 from its lower Cholesky factor L, in full (exactly symmetric).
void spd_inverse(const Eigen::MatrixXd& L, Eigen::MatrixXd& Ainv);
/// A = (A + A^T) / 2 in place.
void symmetrize(Eigen::MatrixXd& A);

}  // namespace helisynth::detail::dense
