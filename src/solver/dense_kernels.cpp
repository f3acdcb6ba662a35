#include "solver/dense_kernels.hpp"

#include <algorithm>
#include <cstddef>

#include "solver/lapack.hpp"

namespace helisynth::detail::dense {
namespace {

int rows(const Eigen::MatrixXd& A) { return static_cast<int>(A.rows()); }

// B = op(L)^-1 B, B op(L)^-1 (dtrsm) or op(L) B, B op(L) (dtrmm): the two share their arguments.
using TriangularRoutine = void (*)(const char*, const char*, const char*, const char*, const int*, const int*,
                                   const double*, const double*, const int*, double*, const int*, std::size_t,
                                   std::size_t, std::size_t, std::size_t);

void triangular(TriangularRoutine routine, bool left, bool trans, const Eigen::MatrixXd& L, Eigen::MatrixXd& B) {
  const int m = rows(B), n = static_cast<int>(B.cols());
  if (m == 0 || n == 0) return;
  const char side = left ? 'L' : 'R', uplo = 'L', ta = trans ? 'T' : 'N', diag = 'N';
  const double one = 1.0;
  const int ldl = rows(L);
  routine(&side, &uplo, &ta, &diag, &m, &n, &one, L.data(), &ldl, B.data(), &m, 1, 1, 1, 1);
}

}  // namespace

void gemm(bool ta, bool tb, double alpha, const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double beta,
          Eigen::MatrixXd& C) {
  const int m = static_cast<int>(ta ? A.cols() : A.rows());
  const int k = static_cast<int>(ta ? A.rows() : A.cols());
  const int n = static_cast<int>(tb ? B.rows() : B.cols());
  if (beta == 0.0) C.resize(m, n);
  if (m == 0 || n == 0) return;
  const char a = ta ? 'T' : 'N', b = tb ? 'T' : 'N';
  const int lda = std::max(1, rows(A)), ldb = std::max(1, rows(B)), ldc = std::max(1, rows(C));
  dgemm_(&a, &b, &m, &n, &k, &alpha, A.data(), &lda, B.data(), &ldb, &beta, C.data(), &ldc, 1, 1);
}

bool cholesky(const Eigen::MatrixXd& A, Eigen::MatrixXd& L) {
  L = A;
  const int n = rows(A);
  if (n == 0) return true;
  const char lower = 'L';
  int info = 0;
  dpotrf_(&lower, &n, L.data(), &n, &info, 1);
  if (info != 0) return false;
  L.triangularView<Eigen::StrictlyUpper>().setZero();
  return true;
}

void trsm(bool left, bool trans, const Eigen::MatrixXd& L, Eigen::MatrixXd& B) {
  triangular(dtrsm_, left, trans, L, B);
}

void trmm(bool left, bool trans, const Eigen::MatrixXd& L, Eigen::MatrixXd& B) {
  triangular(dtrmm_, left, trans, L, B);
}

void spd_inverse(const Eigen::MatrixXd& L, Eigen::MatrixXd& Ainv) {
  Ainv = L;
  const int n = rows(L);
  if (n == 0) return;
  const char lower = 'L';
  int info = 0;
  dpotri_(&lower, &n, Ainv.data(), &n, &info, 1);
  Ainv.triangularView<Eigen::StrictlyUpper>() = Ainv.transpose();
}

void symmetrize(Eigen::MatrixXd& A) {
  const Eigen::Index n = A.rows();
  for (Eigen::Index j = 0; j < n; ++j)
    for (Eigen::Index i = j + 1; i < n; ++i) A(i, j) = A(j, i) = 0.5 * (A(i, j) + A(j, i));
}

}  // namespace helisynth::detail::dense
