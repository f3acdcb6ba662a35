// LMI (31): the affine builder against hand-written blocks, the direct block table, and the
// Schur-complement route back to (29) after the bounds (30).
#include <gtest/gtest.h>

#include <random>

#include <Eigen/Eigenvalues>

#include "helisynth/lmi.hpp"

using namespace helisynth;

namespace {

LmiParams params(int n, LmiLayout layout = LmiLayout::Corrected) {
  LmiParams p;
  p.M1 = 0.2;
  p.M2 = 0.3;
  p.channels = n;
  p.layout = layout;
  const double eps[6] = {1.1, 1.3, 0.7, 0.9, 1.7, 0.4};
  for (std::size_t i = 0; i < 6; ++i) p.epsilon[i].value = eps[i];
  return p;
}

Eigen::MatrixXd random_matrix(std::mt19937& rng, int n) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::MatrixXd M(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) M(i, j) = u(rng);
  return M;
}

Decision random_decision(std::mt19937& rng, int n, const LmiParams& p) {
  Decision d;
  Eigen::MatrixXd A = random_matrix(rng, n);
  d.P1 = A * A.transpose() + 3.0 * Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd B = random_matrix(rng, n);
  d.P3 = B * B.transpose() + 2.0 * Eigen::MatrixXd::Identity(n, n);
  d.P2 = random_matrix(rng, n);
  d.X = random_matrix(rng, n);
  d.Y = random_matrix(rng, n);
  d.gamma = 0.37;
  for (std::size_t i = 0; i < 6; ++i) d.epsilon[i] = p.epsilon[i].value;
  return d;
}

}  // namespace

// n = 1: every entry of the 10 x 10 matrix written out by hand from MODEL.md's table.
TEST(LmiBuilder, ScalarCaseMatchesHandWrittenMatrix) {
  LmiParams p = params(1);
  Lmi lmi = build_lmi(p);
  ASSERT_EQ(lmi.variables.count, 6);  // p1, p2, p3, x, y, gamma
  Decision d;
  d.P1 = Eigen::MatrixXd::Constant(1, 1, 2.0);
  d.P2 = Eigen::MatrixXd::Constant(1, 1, -0.5);
  d.P3 = Eigen::MatrixXd::Constant(1, 1, 3.0);
  d.X = Eigen::MatrixXd::Constant(1, 1, 0.25);
  d.Y = Eigen::MatrixXd::Constant(1, 1, 1.5);
  d.gamma = 0.1;
  for (std::size_t i = 0; i < 6; ++i) d.epsilon[i] = p.epsilon[i].value;
  const double e1 = 1.1, e2 = 1.3, e3 = 0.7, e4 = 0.9, e5 = 1.7, e6 = 0.4;
  const double p1 = 2.0, p2 = -0.5, p3 = 3.0, x = 0.25, y = 1.5, g = 0.1;
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(10, 10);
  H(0, 0) = -2 * x + (e3 + e4) * 0.2 + g;
  H(0, 1) = p1 - y;
  H(0, 2) = x;
  H(0, 3) = p2;
  H(0, 4) = y;
  H(0, 5) = p2;
  H(1, 1) = 2 * p2 + (e3 + e4) * 0.3 + g;
  H(1, 6) = p2;
  H(1, 7) = p3;
  H(1, 8) = 1;
  H(1, 9) = 1;
  const double diag[8] = {-e5, -e6, -e6, -e3, -e5, -e4, -e1, -e2};
  for (int i = 0; i < 8; ++i) H(i + 2, i + 2) = diag[i];
  H.triangularView<Eigen::StrictlyLower>() = H.transpose().triangularView<Eigen::StrictlyLower>();

  const Eigen::VectorXd xv = pack(lmi, d);
  EXPECT_LT((lmi.blocks[0].evaluate(xv) - H).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((assemble_M(d, p) - H).cwiseAbs().maxCoeff(), 1e-15);
  // Side conditions: -P, eps5 - p1, eps6 - p3, -gamma.
  Eigen::Matrix2d P;
  P << p1, p2, p2, p3;
  EXPECT_LT((lmi.blocks[1].evaluate(xv) + P).norm(), 1e-15);
  EXPECT_DOUBLE_EQ(lmi.blocks[2].evaluate(xv)(0, 0), e5 - p1);
  EXPECT_DOUBLE_EQ(lmi.blocks[3].evaluate(xv)(0, 0), e6 - p3);
  EXPECT_DOUBLE_EQ(lmi.blocks[4].evaluate(xv)(0, 0), -g);
}

// The affine form and the direct block table are two independent routes to M(x).
TEST(LmiBuilder, AffineFormEqualsDirectAssemblyForBothLayoutsAndFreeEps) {
  std::mt19937 rng(7);
  for (LmiLayout layout : {LmiLayout::Corrected, LmiLayout::AsPrinted}) {
    for (bool free_eps : {false, true}) {
      LmiParams p = params(3, layout);
      if (free_eps)
        for (auto& e : p.epsilon) {
          e.free = true;
          e.min = 0.1;
          e.max = 10.0;
        }
      Lmi lmi = build_lmi(p);
      Decision d = random_decision(rng, 3, p);
      if (free_eps)
        for (std::size_t i = 0; i < 6; ++i) d.epsilon[i] = 0.5 + 0.3 * static_cast<double>(i);
      const Eigen::VectorXd x = pack(lmi, d);
      const Eigen::MatrixXd A = lmi.blocks[0].evaluate(x);
      EXPECT_LT((A - assemble_M(d, p)).cwiseAbs().maxCoeff(), 1e-14);
      EXPECT_LT((A - A.transpose()).cwiseAbs().maxCoeff(), 0.0 + 1e-300);
      // pack/unpack round trip
      Decision back = unpack(lmi, x);
      EXPECT_EQ((back.P1 - d.P1).norm(), 0.0);
      EXPECT_EQ((back.Y - d.Y).norm(), 0.0);
      EXPECT_EQ(back.epsilon, d.epsilon);
    }
  }
}

TEST(LmiBuilder, FreeEpsilonBoundsAreHardOneByOneBlocks) {
  LmiParams p = params(2);
  p.epsilon[2].free = true;
  p.epsilon[2].min = 0.25;
  p.epsilon[2].max = 4.0;
  Lmi lmi = build_lmi(p);
  ASSERT_EQ(lmi.blocks.size(), 7u);
  EXPECT_EQ(lmi.blocks[5].name, "eps3-min");
  EXPECT_FALSE(lmi.blocks[5].relaxed);
  EXPECT_FALSE(lmi.blocks[6].relaxed);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(lmi.variables.count);
  x[lmi.variables.eps[2]] = 1.0;
  EXPECT_DOUBLE_EQ(lmi.blocks[5].evaluate(x)(0, 0), 0.25 - 1.0);
  EXPECT_DOUBLE_EQ(lmi.blocks[6].evaluate(x)(0, 0), 1.0 - 4.0);
}

// Schur complement of (31) with respect to its diagonal blocks 3..10 (all -eps I) is
//   [[Pi11 + X^T X/eps5 + P2 P2^T/eps6 + Y Y^T/eps6 + P2 P2^T/eps3,  P1 - Y],
//    [ . ,  Pi22 + P2^T P2/eps5 + P3^2/eps4 + I/eps1 + I/eps2]],
// which is (29) after the bounds (30) once X = P1 L1, Y = L2^T P3 are substituted:
// eps5^-1 L1^T P1 P1 L1 replaces eps5 L1^T L1 and eps6^-1 Y Y^T replaces eps6 L2^T L2.
TEST(LmiSchur, ComplementOf31IsEq29AfterBounds30) {
  std::mt19937 rng(11);
  const int n = 3;
  LmiParams p = params(n);
  Decision d = random_decision(rng, n, p);
  const auto& e = d.epsilon;
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  const Eigen::MatrixXd M = assemble_M(d, p);
  const Eigen::MatrixXd A = M.topLeftCorner(2 * n, 2 * n);
  const Eigen::MatrixXd Bm = M.topRightCorner(2 * n, 8 * n);
  const Eigen::MatrixXd D = M.bottomRightCorner(8 * n, 8 * n);
  const Eigen::MatrixXd schur = A - Bm * D.inverse() * Bm.transpose();

  const Gains g = extract_gains(d);
  const Eigen::MatrixXd& L1 = g.L1;
  const Eigen::MatrixXd& L2 = g.L2;
  Eigen::MatrixXd Pi11 = -(d.P1 * L1 + (d.P1 * L1).transpose()) + (e[2] + e[3]) * p.M1 * I + d.gamma * I;
  Pi11 += L1.transpose() * d.P1 * d.P1 * L1 / e[4];            // eps5^-1 X^T X
  Pi11 += d.P2 * d.P2.transpose() / e[5];                       // eps6^-1 P2 P2^T
  Pi11 += (L2.transpose() * d.P3) * (L2.transpose() * d.P3).transpose() / e[5];  // eps6^-1 Y Y^T
  Pi11 += d.P2 * d.P2.transpose() / e[2];                       // eps3^-1 P2 P2^T
  Eigen::MatrixXd Pi22 = d.P2 + d.P2.transpose() + (e[2] + e[3]) * p.M2 * I + d.gamma * I;
  Pi22 += d.P2.transpose() * d.P2 / e[4] + d.P3 * d.P3 / e[3] + I / e[0] + I / e[1];
  Eigen::MatrixXd expected(2 * n, 2 * n);
  expected << Pi11, d.P1 - L2.transpose() * d.P3, (d.P1 - L2.transpose() * d.P3).transpose(), Pi22;
  EXPECT_LT((schur - expected).cwiseAbs().maxCoeff(), 1e-10);
}

// The layout correction, numerically. -sym(P2 L2) <= eps6^-1 P2 P2^T + eps6 L2^T L2 (Young),
// so LMI (31) must bound eps6 L2^T L2. With Y = L2^T P3 and P3 > eps6 I:
//   corrected block (1,5) = Y   gives eps6^-1 Y Y^T   = eps6^-1 L2^T P3^2 L2 >= eps6 L2^T L2;
//   printed   block (1,5) = Y^T gives eps6^-1 Y^T Y   = eps6^-1 P3 L2 L2^T P3, no such bound.
TEST(LmiSchur, PrintedBlock15DoesNotBoundTheYoungTermButTheCorrectedOneDoes) {
  const double eps6 = 1.0;
  Eigen::Matrix2d P3;
  P3 << 1.01, 0.0, 0.0, 100.0;  // P3 > eps6 I
  Eigen::Matrix2d L2;
  L2 << 0.0, 1.0, 0.0, 0.0;
  const Eigen::Matrix2d Y = L2.transpose() * P3;
  const Eigen::Matrix2d need = eps6 * L2.transpose() * L2;
  auto lambda_min = [](const Eigen::Matrix2d& S) {
    return Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(S).eigenvalues().minCoeff();
  };
  EXPECT_LT(lambda_min(Y.transpose() * Y / eps6 - need), -0.5);  // printed: bound fails
  EXPECT_GE(lambda_min(Y * Y.transpose() / eps6 - need), 0.0);    // corrected: bound holds

  // And for random data the corrected bound always holds.
  std::mt19937 rng(3);
  for (int trial = 0; trial < 200; ++trial) {
    Eigen::MatrixXd B = random_matrix(rng, 3);
    Eigen::MatrixXd P = B * B.transpose() + 1.2 * Eigen::MatrixXd::Identity(3, 3);  // > eps6 = 1
    Eigen::MatrixXd L = random_matrix(rng, 3);
    Eigen::MatrixXd Yr = L.transpose() * P;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Yr * Yr.transpose() - L.transpose() * L);
    EXPECT_GE(es.eigenvalues().minCoeff(), -1e-12);
  }
}

TEST(LmiGains, ExtractedGainsSatisfyTheirDefinitions) {
  std::mt19937 rng(5);
  LmiParams p = params(4);
  Decision d = random_decision(rng, 4, p);
  const Gains g = extract_gains(d);
  EXPECT_LT((d.P1 * g.L1 - d.X).norm(), 1e-12);
  EXPECT_LT((g.L2.transpose() * d.P3 - d.Y).norm(), 1e-12);  // Y = L2^T P3
}

TEST(LmiBuilder, MagnitudeBoundsEveryEntry) {
  std::mt19937 rng(9);
  LmiParams p = params(2);
  Decision d = random_decision(rng, 2, p);
  const Eigen::MatrixXd M = assemble_M(d, p);
  const Eigen::MatrixXd Mag = assemble_M_magnitude(d, p);
  EXPECT_TRUE(((Mag - M.cwiseAbs()).array() >= -1e-15).all());
  // Pi11 diagonal: 2|X_ii| + (eps3 + eps4) M1 + gamma.
  EXPECT_NEAR(Mag(0, 0), 2 * std::abs(d.X(0, 0)) + (0.7 + 0.9) * 0.2 + 0.37, 1e-15);
}
