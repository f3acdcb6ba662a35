#pragma once
// Internal: the path-following's own dense solves (predictor, Newton decrement, first mu).
#include <optional>

#include <Eigen/Core>

namespace helisynth::detail {

/// Solves H x = b for a symmetric positive definite H (lower triangle read) by LAPACK's
/// blocked Cholesky (dpotrf/dpotrs): nullopt when the factorisation finds H not positive
/// definite. OpenBLAS's kernels are 2-4x Eigen's portable ones from a few hundred unknowns on
/// (docs/PERFORMANCE.md).
std::optional<Eigen::VectorXd> spd_solve(const Eigen::MatrixXd& H, const Eigen::VectorXd& b);

}  // namespace helisynth::detail
