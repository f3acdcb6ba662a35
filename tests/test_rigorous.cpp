// Rigorous definiteness and infeasibility proofs (MODEL.md section 7). Every expected number
// comes from a route independent of the code under test: exact binary constructions, an
// exact-rational eigenvalue bisection, or a hand-computed dual.
#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "helisynth/lmi.hpp"
#include "helisynth/verify.hpp"

namespace helisynth {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr double kU = 0x1p-53;

MatrixXd zeros(int m) { return MatrixXd::Zero(m, m); }

// Q = I - (2/m) 1 1^T is a Householder reflector whose entries for m = 8 are 3/4 and -1/4, and
// Q diag(d) Q^T has entries sum_k q_ik d_k q_jk in sixteenths of the d_k: for the dyadic d
// used here every operation is exact, so the stored matrix IS Q diag(d) Q^T and its
// eigenvalues are exactly d. The test checks that exactness instead of trusting it.
MatrixXd householder_8() { return MatrixXd::Identity(8, 8) - MatrixXd::Constant(8, 8, 0.25); }

MatrixXd exact_spectral(const VectorXd& d) {
  const MatrixXd Q = householder_8();
  return Q * d.asDiagonal() * Q.transpose();
}

VectorXd spectrum(double smallest) {
  VectorXd d(8);
  d << smallest, 0.5, 1, 2, 3, 5, 8, 13;
  return d;
}

bool is_exact_spectral(const MatrixXd& A, const VectorXd& d) {
  const MatrixXd Q = householder_8();
  // Q is orthogonal and symmetric, so Q A Q must give back diag(d) exactly if A was exact.
  return Q * Q == MatrixXd::Identity(8, 8) && Q * A * Q == MatrixXd(d.asDiagonal());
}

// The proof for the matrix of exact spectrum d (checked exact first).
DefinitenessProof proof_of_exact_spectrum(const VectorXd& d) {
  const MatrixXd A = exact_spectral(d);
  EXPECT_TRUE(is_exact_spectral(A, d));
  return prove_positive_definite(A, MatrixXd::Zero(8, 8));
}

TEST(ProvePositiveDefinite, HouseholderSpectrumWithKnownMinimum) {
  const VectorXd d = spectrum(0x1p-20);
  const DefinitenessProof p = proof_of_exact_spectrum(d);
  ASSERT_TRUE(p.proven) << p.detail;
  EXPECT_LE(p.lower_bound, 0x1p-20);
  EXPECT_GE(p.lower_bound, 0.98 * 0x1p-20) << p.detail;
  EXPECT_GT(p.shift, p.lower_bound);
}

TEST(ProvePositiveDefinite, IdentityBoundJustBelowOne) {
  const DefinitenessProof p = prove_positive_definite(MatrixXd::Identity(5, 5), zeros(5));
  ASSERT_TRUE(p.proven) << p.detail;
  EXPECT_LE(p.lower_bound, 1.0);
  EXPECT_GE(p.lower_bound, 0.98);
}

// lambda_min of the true Hilbert matrix H_ij = 1/(i+j+1), bracketed to 17 digits by bisection
// on the inertia of H - sI (LDL^T in exact rational arithmetic, Python fractions; Sylvester's
// law: #negative pivots = #eigenvalues below s). Agrees with the literature value
// 1.0932e-13 for order 10.
struct HilbertCase {
  int order;
  double lambda_min;
};

class Hilbert : public ::testing::TestWithParam<HilbertCase> {};

TEST_P(Hilbert, TrueMatrixProvenWithBoundBelowExactMinimum) {
  const HilbertCase c = GetParam();
  MatrixXd H(c.order, c.order);
  for (int i = 0; i < c.order; ++i)
    for (int j = 0; j < c.order; ++j) H(i, j) = 1.0 / (i + j + 1);
  // fl(1/k) = (1/k)/(1 + delta) with |delta| <= u, so |1/k - fl(1/k)| <= u fl(1/k): this is
  // an entrywise bound on |H_true - H| (u * x is exact for these normal x).
  const MatrixXd entry_error = kU * H;
  const DefinitenessProof p = prove_positive_definite(H, entry_error);
  ASSERT_TRUE(p.proven) << p.detail;
  EXPECT_LT(p.lower_bound, c.lambda_min);
  EXPECT_GT(p.lower_bound, 0.8 * c.lambda_min) << p.detail;
}

INSTANTIATE_TEST_SUITE_P(Orders, Hilbert,
                         ::testing::Values(HilbertCase{6, 1.08279948456554978e-07},
                                           HilbertCase{8, 1.11153896637244239e-10},
                                           HilbertCase{10, 1.09315381937966572e-13}));

TEST(ProvePositiveDefinite, IndefiniteNotProven) {
  const VectorXd d = spectrum(-1);
  const DefinitenessProof p = prove_positive_definite(exact_spectral(d), zeros(8));
  EXPECT_FALSE(p.proven) << p.detail;
}

TEST(ProvePositiveDefinite, SingularNotProven) {
  const VectorXd d = spectrum(0);
  const MatrixXd A = exact_spectral(d);
  ASSERT_TRUE(is_exact_spectral(A, d));
  EXPECT_FALSE(prove_positive_definite(A, zeros(8)).proven);
}

TEST(ProvePositiveDefinite, NegativeDefiniteNotProven) {
  EXPECT_FALSE(prove_positive_definite(-MatrixXd::Identity(3, 3), zeros(3)).proven);
}

// Fibonacci: F(n-1) F(n+1) - F(n)^2 = (-1)^n, and F(39..42) are exact doubles.
constexpr double kF39 = 63245986, kF40 = 102334155, kF41 = 165580141, kF42 = 267914296;

TEST(ProvePositiveDefinite, PositiveDefiniteBelowResolutionNotProven) {
  // det = F39 F41 - F40^2 = 1, trace ~ 2.3e8: lambda_min ~ 4.4e-9, ~2e-17 relative to the
  // norm. Positive definite in exact arithmetic, but far below what rounding can resolve.
  MatrixXd A(2, 2);
  A << kF39, kF40, kF40, kF41;
  const DefinitenessProof p = prove_positive_definite(A, zeros(2));
  EXPECT_FALSE(p.proven) << p.detail;
}

TEST(ProvePositiveDefinite, IndefiniteByOneUlpOfDeterminantNotProven) {
  // det = F40 F42 - F41^2 = -1: indefinite with lambda_min ~ -2.7e-9. Plain floating-point
  // Cholesky cannot see the sign of the last pivot (-1/F40 against rounding ~ u F42), so
  // a naive "Cholesky succeeded" test gets it wrong (Eigen 3.4 LLT reports success on it).
  MatrixXd A(2, 2);
  A << kF40, kF41, kF41, kF42;
  const DefinitenessProof p = prove_positive_definite(A, zeros(2));
  EXPECT_FALSE(p.proven) << p.detail;
}

TEST(ProvePositiveDefinite, EntryErrorLargerThanMinimumNotProven) {
  const VectorXd d = spectrum(0x1p-20);
  const MatrixXd A = exact_spectral(d);
  // Within this bound lies A_true = A - 2^-21 s s^T, s = sign(Q e1) = (1, -1, ..., -1), and
  // for x = Q e1 = (3/4, -1/4, ..., -1/4): x^T A_true x = 2^-20 - 2^-21 (5/2)^2 < 0.
  const DefinitenessProof p = prove_positive_definite(A, MatrixXd::Constant(8, 8, 0x1p-21));
  EXPECT_FALSE(p.proven) << p.detail;
}

TEST(ProvePositiveDefinite, EntryErrorSmallerThanMinimumCostsItsNorm) {
  const VectorXd d = spectrum(0x1p-20);
  const MatrixXd A = exact_spectral(d);
  // ||E||_F = 8 * 2^-24 = lambda_min / 2.
  const DefinitenessProof p = prove_positive_definite(A, MatrixXd::Constant(8, 8, 0x1p-24));
  ASSERT_TRUE(p.proven) << p.detail;
  EXPECT_LE(p.lower_bound, 0x1p-21);
  EXPECT_GE(p.lower_bound, 0.48 * 0x1p-20);
}

TEST(ProvePositiveDefinite, NonFiniteNotProven) {
  MatrixXd A = MatrixXd::Identity(3, 3);
  A(1, 0) = A(0, 1) = std::numeric_limits<double>::quiet_NaN();
  DefinitenessProof p = prove_positive_definite(A, zeros(3));
  EXPECT_FALSE(p.proven);
  EXPECT_NE(p.detail.find("non-finite"), std::string::npos) << p.detail;

  A = MatrixXd::Identity(3, 3);
  A(2, 2) = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(prove_positive_definite(A, zeros(3)).proven);

  MatrixXd E = zeros(3);
  E(0, 0) = std::numeric_limits<double>::quiet_NaN();
  p = prove_positive_definite(MatrixXd::Identity(3, 3), E);
  EXPECT_FALSE(p.proven);
  EXPECT_NE(p.detail.find("entry_error"), std::string::npos) << p.detail;
}

TEST(ProvePositiveDefinite, MalformedInputNotProven) {
  EXPECT_FALSE(prove_positive_definite(MatrixXd::Identity(3, 2), MatrixXd::Zero(3, 2)).proven);
  EXPECT_FALSE(prove_positive_definite(MatrixXd::Identity(3, 3), zeros(2)).proven);
  EXPECT_FALSE(prove_positive_definite(MatrixXd(0, 0), MatrixXd(0, 0)).proven);
  MatrixXd E = zeros(3);
  E(1, 1) = -1e-3;
  EXPECT_FALSE(prove_positive_definite(MatrixXd::Identity(3, 3), E).proven);
}

TEST(ProvePositiveDefinite, ScaleInvariantDownToUnderflowAndUpToOverflow) {
  const VectorXd d = spectrum(0x1p-20);
  for (const double scale : {0x1p-1000, 0x1p+900}) {
    const MatrixXd A = scale * exact_spectral(d);
    const DefinitenessProof p = prove_positive_definite(A, zeros(8));
    ASSERT_TRUE(p.proven) << "scale " << scale << ": " << p.detail;
    EXPECT_LE(p.lower_bound, scale * 0x1p-20);
    EXPECT_GE(p.lower_bound, 0.98 * scale * 0x1p-20);
  }
}

TEST(ProvePositiveDefinite, ReadsLowerTriangleOnly) {
  const VectorXd d = spectrum(0x1p-20);
  MatrixXd A = exact_spectral(d);
  A.triangularView<Eigen::StrictlyUpper>().setConstant(-100.0);
  EXPECT_TRUE(prove_positive_definite(A, zeros(8)).proven);
}

// --- prove_infeasible -------------------------------------------------------------------

AffineBlock scalar_block(const char* name, double f0, double f1) {
  AffineBlock b;
  b.name = name;
  b.size = 1;
  b.F0 = MatrixXd::Constant(1, 1, f0);
  b.F = {{SymEntry{0, 0, f1}}};
  return b;
}

// x <= -1 and x >= 1 as the "<= 0" blocks 1 + x and 1 - x.
Lmi contradictory_bounds() {
  Lmi lmi;
  lmi.variables.count = 1;
  lmi.variables.names = {"x"};
  lmi.blocks = {scalar_block("x<=-1", 1.0, 1.0), scalar_block("x>=1", 1.0, -1.0)};
  return lmi;
}

std::vector<MatrixXd> scalars(std::initializer_list<double> z) {
  std::vector<MatrixXd> out;
  for (const double v : z) out.push_back(MatrixXd::Constant(1, 1, v));
  return out;
}

TEST(ProveInfeasible, ExactDualGivesInfiniteRadius) {
  // Z = (1, 1): c0 = 1 + 1 = 2, r = 1 - 1 = 0.
  const DualProof p = prove_infeasible(contradictory_bounds(), scalars({1.0, 1.0}));
  ASSERT_TRUE(p.proven) << p.detail;
  EXPECT_EQ(p.objective_lower, 2.0);
  EXPECT_EQ(p.residual_l1_upper, 0.0);
  EXPECT_EQ(p.radius, std::numeric_limits<double>::infinity());
}

TEST(ProveInfeasible, PerturbedDualGivesHandComputedRadius) {
  // Z = (1, 0.5): c0 = 1.5, r = 1 - 0.5 = 0.5, radius = 1.5 / 0.5 = 3. Check by hand:
  // (1 + x) + 0.5 (1 - x) = 1.5 + 0.5 x < 0 needs x < -3.
  const DualProof p = prove_infeasible(contradictory_bounds(), scalars({1.0, 0.5}));
  ASSERT_TRUE(p.proven) << p.detail;
  EXPECT_EQ(p.objective_lower, 1.5);
  EXPECT_EQ(p.residual_l1_upper, 0.5);
  EXPECT_EQ(p.radius, 3.0);
}

TEST(ProveInfeasible, InexactArithmeticRoundsTheSafeWay) {
  // Z = (0.1, 0.3): c0 = 0.4 and r = -0.2 in exact arithmetic on the stored doubles; the
  // bounds must bracket the real-number values of the stored data.
  const DualProof p = prove_infeasible(contradictory_bounds(), scalars({0.1, 0.3}));
  ASSERT_TRUE(p.proven) << p.detail;
  // c0 = fl(0.1) + fl(0.3) exactly is 0.4000000000000000222 > fl(0.1 + 0.3) = 0.4 exactly;
  // its lower bound may be 0.4 or one ulp below, never above the real sum.
  EXPECT_LE(p.objective_lower, 0.4000000000000000222);
  EXPECT_GE(p.objective_lower, std::nextafter(0.4, 0.0));
  EXPECT_GE(p.residual_l1_upper, 0.3 - 0.1);
  EXPECT_NEAR(p.radius, 2.0, 1e-14);
  EXPECT_LE(p.radius, p.objective_lower / (0.3 - 0.1) * (1 + 1e-15));
}

TEST(ProveInfeasible, MatrixBlockWithOffDiagonalDual) {
  // F(x) = [[x, 1], [1, -x]] has det = -x^2 - 1 < 0: never negative semidefinite.
  // Z = [[1, 1/2], [1/2, 1]] > 0: <Z, F0> = 2 * 1/2 = 1, <Z, F1> = Z11 - Z22 = 0.
  AffineBlock b;
  b.name = "indefinite";
  b.size = 2;
  b.F0 = (MatrixXd(2, 2) << 0, 1, 1, 0).finished();
  b.F = {{SymEntry{0, 0, 1.0}, SymEntry{1, 1, -1.0}}};
  Lmi lmi;
  lmi.variables.count = 1;
  lmi.blocks = {b};

  DualProof p = prove_infeasible(lmi, {(MatrixXd(2, 2) << 1, 0.5, 0.5, 1).finished()});
  ASSERT_TRUE(p.proven) << p.detail;
  EXPECT_EQ(p.objective_lower, 1.0);
  EXPECT_EQ(p.radius, std::numeric_limits<double>::infinity());

  // Z22 = 3/4: r = 1/4, radius = 1 / (1/4) = 4.
  p = prove_infeasible(lmi, {(MatrixXd(2, 2) << 1, 0.5, 0.5, 0.75).finished()});
  ASSERT_TRUE(p.proven) << p.detail;
  EXPECT_EQ(p.residual_l1_upper, 0.25);
  EXPECT_EQ(p.radius, 4.0);

  // Singular Z = [[1, 1], [1, 1]] is a valid dual in exact arithmetic, but not provable by a
  // definiteness proof.
  p = prove_infeasible(lmi, {(MatrixXd(2, 2) << 1, 1, 1, 1).finished()});
  EXPECT_FALSE(p.proven);
}

// The claim is about |x|_2, so the radius is c0 / |r|_2 (Cauchy-Schwarz), not c0 / |r|_1.
// F_a = 1 + x1 < 0 and F_b = 1 + x2 < 0 with Z = (3, 4): c0 = 7, r = (3, 4), |r|_1 = 7,
// |r|_2 = 5, radius 7/5. By hand: the feasible set {x1 < -1, x2 < -1} comes closest to the
// origin at (-1, -1), |x|_2 = sqrt(2) > 1.4, so the radius is sound; the 1-norm radius
// would prove only |x|_2 <= 1.
TEST(ProveInfeasible, RadiusUsesTheTwoNormOfTheResidual) {
  AffineBlock a = scalar_block("a", 1.0, 1.0);
  AffineBlock b;
  b.name = "b";
  b.size = 1;
  b.F0 = MatrixXd::Constant(1, 1, 1.0);
  b.F = {{}, {SymEntry{0, 0, 1.0}}};
  Lmi lmi;
  lmi.variables.count = 2;
  lmi.blocks = {a, b};
  const DualProof p = prove_infeasible(lmi, scalars({3.0, 4.0}));
  ASSERT_TRUE(p.proven) << p.detail;
  EXPECT_EQ(p.objective_lower, 7.0);
  EXPECT_EQ(p.residual_l1_upper, 7.0);
  EXPECT_EQ(p.residual_l2_upper, 5.0);
  EXPECT_EQ(p.radius, 7.0 / 5.0);
  EXPECT_LT(p.radius, std::sqrt(2.0));
}

TEST(ProveInfeasible, ZeroBlockIsAllowed) {
  Lmi lmi = contradictory_bounds();
  lmi.blocks.push_back(scalar_block("unused", -5.0, 7.0));
  const DualProof p = prove_infeasible(lmi, scalars({1.0, 1.0, 0.0}));
  ASSERT_TRUE(p.proven) << p.detail;
  EXPECT_EQ(p.radius, std::numeric_limits<double>::infinity());
}

TEST(ProveInfeasible, NotPositiveSemidefiniteNotProven) {
  const DualProof p = prove_infeasible(contradictory_bounds(), scalars({1.0, -1.0}));
  EXPECT_FALSE(p.proven);
  EXPECT_NE(p.detail.find("positive semidefinite"), std::string::npos) << p.detail;
}

TEST(ProveInfeasible, NonPositiveObjectiveNotProven) {
  Lmi lmi = contradictory_bounds();
  lmi.blocks[0].F0(0, 0) = -3.0;  // x <= 3 and x >= 1 is feasible; Z = (1, 1) gives c0 = -2
  const DualProof p = prove_infeasible(lmi, scalars({1.0, 1.0}));
  EXPECT_FALSE(p.proven);
  EXPECT_EQ(p.objective_lower, -2.0);
  EXPECT_FALSE(prove_infeasible(contradictory_bounds(), scalars({0.0, 0.0})).proven);
}

TEST(ProveInfeasible, MalformedDualNotProven) {
  EXPECT_FALSE(prove_infeasible(contradictory_bounds(), scalars({1.0})).proven);
  std::vector<MatrixXd> z = scalars({1.0, 1.0});
  z[1] = MatrixXd::Identity(2, 2);
  EXPECT_FALSE(prove_infeasible(contradictory_bounds(), z).proven);
  z = scalars({1.0, std::numeric_limits<double>::quiet_NaN()});
  EXPECT_FALSE(prove_infeasible(contradictory_bounds(), z).proven);

  Lmi lmi;
  lmi.variables.count = 1;
  AffineBlock b;
  b.name = "m";
  b.size = 2;
  b.F0 = (MatrixXd(2, 2) << 0, 1, 1, 0).finished();
  b.F = {{SymEntry{0, 0, 1.0}, SymEntry{1, 1, -1.0}}};
  lmi.blocks = {b};
  const DualProof p = prove_infeasible(lmi, {(MatrixXd(2, 2) << 1, 0.5, 0.25, 1).finished()});
  EXPECT_FALSE(p.proven);
  EXPECT_NE(p.detail.find("symmetric"), std::string::npos) << p.detail;
}

// --- bounds the verifier compares reported numbers with ----------------------------------

// A with the exact spectrum d (Householder similarity, exact in binary): lambda_min = 2^-20 is
// bracketed, and the Rayleigh bound is within a few ulps of the norm above it.
TEST(ProvePositiveDefinite, UpperBoundOnLambdaMinBracketsTheExactValue) {
  const VectorXd d = spectrum(0x1p-20);
  const DefinitenessProof p = proof_of_exact_spectrum(d);
  ASSERT_TRUE(p.proven) << p.detail;
  EXPECT_LE(p.lower_bound, 0x1p-20);
  EXPECT_GE(p.upper_bound, 0x1p-20);
  EXPECT_LE(p.upper_bound, 0x1p-20 + 1e-13 * d.maxCoeff());
}

// The entry error widens the upper bound: for the Rayleigh vector v (unit, any of I's
// eigenvectors), v^T A_true v <= 1 + e (sum |v_i|)^2 with E = e * ones, and
// 1 <= (sum |v_i|)^2 <= 8.
TEST(ProvePositiveDefinite, UpperBoundAccountsForTheEntryError) {
  const MatrixXd A = MatrixXd::Identity(8, 8);
  const MatrixXd E = MatrixXd::Constant(8, 8, 1e-3);
  const DefinitenessProof p = prove_positive_definite(A, E);
  ASSERT_TRUE(p.proven) << p.detail;
  EXPECT_LE(p.lower_bound, 1.0 - 8e-3);  // |E|_F = 8e-3
  EXPECT_GE(p.upper_bound, 1.0 + 1e-3);
  EXPECT_LE(p.upper_bound, 1.0 + 8e-3 + 1e-12);
}

// --- rounding of F_k0 and of the coefficients in the dual proof ----------------------------

// x <= -1 + 2^-50 ... as blocks 1 - 2^-50 + x <= 0 and 1 - x <= 0 with Z = (1, 1): exact
// c0 = 2 - 2^-50, r = 0. If each F_k0 may be off by 1 (absurdly), c0 - 2 < 0: not proven.
TEST(ProveInfeasible, F0ErrorLowersTheObjective) {
  Lmi lmi = contradictory_bounds();
  lmi.blocks[0].F0(0, 0) = 1.0 - 0x1p-50;
  const std::vector<MatrixXd> small = scalars({0x1p-10, 0x1p-10});
  DualProof p = prove_infeasible(lmi, scalars({1.0, 1.0}), small);
  ASSERT_TRUE(p.proven) << p.detail;
  EXPECT_EQ(p.objective_lower, 2.0 - 0x1p-50 - 0x1p-9);  // exact in binary
  p = prove_infeasible(lmi, scalars({1.0, 1.0}), scalars({1.0, 1.0}));
  EXPECT_FALSE(p.proven);
  EXPECT_EQ(p.objective_lower, -0x1p-50);
}

// Z = (1, 1) gives r = 1 - 1 = 0 exactly (infinite radius). If every coefficient may be off
// by 2^-20 relative, |r| <= 2 * 2^-20 and the radius is c0 / 2^-19 = 2 * 2^19 = 2^20.
TEST(ProveInfeasible, CoefficientErrorBoundsTheRadius) {
  const DualProof p = prove_infeasible(contradictory_bounds(), scalars({1.0, 1.0}), {}, 0x1p-20);
  ASSERT_TRUE(p.proven) << p.detail;
  EXPECT_EQ(p.residual_l1_upper, 0x1p-19);
  EXPECT_EQ(p.radius, 0x1p20);
  EXPECT_EQ(p.relaxed_trace_upper, 2.0);
}

TEST(ProveInfeasible, MalformedRoundingBoundsNotProven) {
  EXPECT_FALSE(prove_infeasible(contradictory_bounds(), scalars({1.0, 1.0}), scalars({1.0})).proven);
  EXPECT_FALSE(
      prove_infeasible(contradictory_bounds(), scalars({1.0, 1.0}), scalars({-1.0, 0.0})).proven);
  EXPECT_FALSE(prove_infeasible(contradictory_bounds(), scalars({1.0, 1.0}), {}, std::nan("")).proven);
}

}  // namespace
}  // namespace helisynth
