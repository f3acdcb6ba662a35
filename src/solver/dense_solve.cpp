#include "solver/dense_solve.hpp"

#include <cstddef>

#include "solver/lapack.hpp"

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
