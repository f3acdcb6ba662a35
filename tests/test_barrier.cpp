// The barrier's Hessian (Kronecker-structured assembly, src/barrier.cpp) against the
// textbook formula evaluated densely and independently: with dS/dx_i = -F_i, dS/dt = I,
//   H_ab = sum_k mu w_k tr(S_k^-1 D_a S_k^-1 D_b),  D_i = -F_i (dense), D_t = I (relaxed blocks),
// plus the radius term -mu log(1 - sum_i w_i x_i^2 / R^2); S_k^-1 by LU, not by Cholesky.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include <Eigen/Dense>

#include "solver/barrier.hpp"
#include "helisynth/lmi.hpp"

namespace helisynth {
namespace {

Eigen::MatrixXd dense(const std::vector<SymEntry>& F, int m) {
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(m, m);
  for (const auto& e : F) D(e.row, e.col) += e.value;
  return D;
}

// The Feasibility-mode Hessian at z = (x, t) from the definition.
Eigen::MatrixXd reference_hessian(const Lmi& lmi, double mu, double radius, const Eigen::VectorXd& z) {
  const int nx = lmi.variables.count;
  const Eigen::VectorXd x = z.head(nx);
  const double t = z[nx];
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(nx + 1, nx + 1);
  for (std::size_t k = 0; k < lmi.blocks.size(); ++k) {
    const AffineBlock& b = lmi.blocks[k];
    const double w = lmi.block_weight.empty() ? 1.0 : lmi.block_weight[k];
    Eigen::MatrixXd S = -b.F0;
    for (int i = 0; i < nx; ++i) S -= x[i] * dense(b.F[static_cast<std::size_t>(i)], b.size);
    if (b.relaxed) S.diagonal().array() += t;
    const Eigen::MatrixXd W = S.partialPivLu().inverse();
    std::vector<Eigen::MatrixXd> WD;  // S^-1 D_a
    for (int i = 0; i < nx; ++i) WD.push_back(-W * dense(b.F[static_cast<std::size_t>(i)], b.size));
    WD.push_back(b.relaxed ? W : Eigen::MatrixXd::Zero(b.size, b.size));
    for (int a = 0; a <= nx; ++a)
      for (int c = 0; c <= nx; ++c) H(a, c) += mu * w * (WD[static_cast<std::size_t>(a)] * WD[static_cast<std::size_t>(c)]).trace();
  }
  Eigen::VectorXd v = Eigen::VectorXd::Ones(nx);  // norm weights
  if (!lmi.norm_weight.empty()) v = Eigen::Map<const Eigen::VectorXd>(lmi.norm_weight.data(), nx);
  const double s = 1.0 - v.dot(x.cwiseAbs2()) / (radius * radius);
  const Eigen::VectorXd u = v.cwiseProduct(x) / (radius * radius);  // -ds/dx / 2
  H.topLeftCorner(nx, nx).diagonal() += (2.0 * mu / s) * v / (radius * radius);
  H.topLeftCorner(nx, nx) += (4.0 * mu / (s * s)) * u * u.transpose();
  return H;
}

LmiParams random_params(std::mt19937& rng, int n, bool free_eps, LmiLayout layout) {
  std::uniform_real_distribution<double> U(0.0, 1.0);
  LmiParams p;
  p.channels = n;
  p.layout = layout;
  p.M1 = 0.01 + U(rng);
  p.M2 = 0.01 + U(rng);
  for (auto& e : p.epsilon) {
    e.value = 0.2 + 2.0 * U(rng);
    e.free = free_eps;
    e.min = 0.1;
    e.max = 5.0;
  }
  return p;
}

// A random point with S_k > 0: x ~ N(0, 0.3^2), free eps inside their bounds, t one above
// the largest eigenvalue of the relaxed blocks.
Eigen::VectorXd random_point(std::mt19937& rng, const Lmi& lmi) {
  std::normal_distribution<double> N(0.0, 0.3);
  std::uniform_real_distribution<double> U(0.2, 4.0);
  Eigen::VectorXd x(lmi.variables.count);
  for (int i = 0; i < x.size(); ++i) x[i] = N(rng);
  for (int e : lmi.variables.eps)
    if (e >= 0) x[e] = U(rng);
  double top = -1e300;
  for (const auto& b : lmi.blocks)
    if (b.relaxed) top = std::max(top, Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(b.evaluate(x)).eigenvalues().maxCoeff());
  Eigen::VectorXd z(x.size() + 1);
  z << x, top + 0.5 + U(rng);
  return z;
}

void expect_hessian_matches(const Lmi& lmi, const Eigen::VectorXd& z, int kronecker_blocks,
                            detail::HessianRoute route = detail::HessianRoute::Kronecker) {
  const double mu = 0.7;
  const double radius = 20.0;
  detail::BarrierFunction f(lmi, detail::BarrierMode::Feasibility, mu, 0.0, radius, route);
  EXPECT_EQ(f.kronecker_blocks(), kronecker_blocks);
  ASSERT_TRUE(f.evaluate(z.data()));
  const Eigen::MatrixXd H = f.hessian();
  const Eigen::MatrixXd R = reference_hessian(lmi, mu, radius, z);
  const double scale = R.cwiseAbs().maxCoeff();
  EXPECT_LE((H - R).cwiseAbs().maxCoeff(), 1e-11 * scale) << "n = " << lmi.variables.n;
  EXPECT_EQ((H - H.transpose()).cwiseAbs().maxCoeff(), 0.0);
}

// The four blocks with matrix variables (M, P, P1-eps5, P3-eps6) take the Kronecker route
// (forced: Automatic uses it from n = 4 on); the entry route on the same data too.
TEST(BarrierHessian, KroneckerAssemblyMatchesTheDefinitionOnRandomData) {
  std::mt19937 rng(2023);
  for (int n : {1, 2, 3})
    for (bool free_eps : {false, true})
      for (LmiLayout layout : {LmiLayout::Corrected, LmiLayout::AsPrinted}) {
        const Lmi lmi = build_lmi(random_params(rng, n, free_eps, layout));
        const Eigen::VectorXd z = random_point(rng, lmi);
        expect_hessian_matches(lmi, z, 4);
        expect_hessian_matches(lmi, z, 0, detail::HessianRoute::Entries);
      }
}

// Automatic: the entry route below n = 4, Kronecker from n = 4 (n = 4 checked here too).
TEST(BarrierHessian, AutomaticRouteByChannelCount) {
  std::mt19937 rng(5);
  for (int n : {3, 4}) {
    const Lmi lmi = build_lmi(random_params(rng, n, true, LmiLayout::Corrected));
    expect_hessian_matches(lmi, random_point(rng, lmi), n >= 4 ? 4 : 0, detail::HessianRoute::Automatic);
  }
}

// Block and norm weights (as in a symmetry reduction) on the same data.
TEST(BarrierHessian, WeightedBlocksMatchTheDefinition) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(0.5, 3.0);
  for (int n : {1, 2, 3}) {
    Lmi lmi = build_lmi(random_params(rng, n, true, LmiLayout::Corrected));
    for (std::size_t k = 0; k < lmi.blocks.size(); ++k) lmi.block_weight.push_back(U(rng));
    for (int i = 0; i < lmi.variables.count; ++i) lmi.norm_weight.push_back(U(rng));
    expect_hessian_matches(lmi, random_point(rng, lmi), 4);
  }
}

// Coefficients that break the Kronecker pattern (one entry of one variable changed, a
// variable moved onto a stray entry) send that block to the entry-by-entry route, with the
// same Hessian as the definition.
TEST(BarrierHessian, BrokenStructureFallsBackToTheEntryRoute) {
  std::mt19937 rng(11);
  for (int n : {2, 3}) {
    Lmi lmi = build_lmi(random_params(rng, n, true, LmiLayout::Corrected));
    // M: one entry of X[1,0] scaled (and its mirror, to stay symmetric).
    auto& FX = lmi.blocks[0].F[static_cast<std::size_t>(lmi.variables.X + n)];
    for (auto& e : FX)
      if (e.row / n == 2 || e.col / n == 2) e.value *= 1.5;  // the X^T entries in block (1,3)
    // P: P2[0,0] also on a diagonal entry of the P1 slice.
    auto& FP = lmi.blocks[1].F[static_cast<std::size_t>(lmi.variables.P2)];
    FP.push_back({1, 1, 0.25});
    std::sort(FP.begin(), FP.end(), [](const SymEntry& a, const SymEntry& b) {
      return a.row != b.row ? a.row < b.row : a.col < b.col;
    });
    expect_hessian_matches(lmi, random_point(rng, lmi), 2);
  }
}

}  // namespace
}  // namespace helisynth
