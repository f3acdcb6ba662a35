#include "solver/dense_solve.hpp"

#include <cstddef>

extern "C" {
// LAPACK (OpenBLAS's), Fortran calling convention with hidden string lengths.
void dpotrf_(const char* uplo, const int* n, double* a, const int* lda, int* info, std::size_t);
void dpotrs_(const char* uplo, const int* n, const int* nrhs, const double* a, const int* lda, double* b,
             const int* ldb, int* info, std::size_t);
}

namespace helisynth::detail {

std::optional<Eigen::VectorXd> spd_solve(const Eigen::MatrixXd& H, const Eigen::VectorXd& b) {
  const int N = static_cast<int>(H.rows());
  if (H.cols() != N || b.size() != N) return std::nullopt;
  if (N == 0) return Eigen::VectorXd();
  Eigen::MatrixXd F = H;
  Eigen::VectorXd x = b;
  const char lower = 'L';
  const int one = 1;
  int status = 0;
  dpotrf_(&lower, &N, F.data(), &N, &status, 1);
  if (status != 0) return std::nullopt;
  dpotrs_(&lower, &N, &one, F.data(), &N, x.data(), &N, &status, 1);
  if (status != 0) return std::nullopt;
  return x;
}

}  // namespace helisynth::detail
