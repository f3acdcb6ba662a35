// M2 of MODEL.md section 4a from the airframe over a body-rate box, against a dense sampling
// of the box, the closed form of D's singular values on a symmetric airframe, the value
// MODEL.md states for the paper's airframe, and |F|^2 / |x2til|^2 on random pairs in the box.
#include <gtest/gtest.h>

#include <random>

#include <Eigen/Dense>

#include "helisynth/error.hpp"
#include "helisynth/lipschitz.hpp"
#include "helisynth/problem.hpp"

namespace helisynth {
namespace {

Airframe paper_airframe() {
  Airframe a;
  a.mass = 8.0;
  a.inertia << 0.26, 0.35, 0.29;
  return a;
}

double sigma_max_sq(const Eigen::Matrix3d& D) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(D);
  return svd.singularValues()(0) * svd.singularValues()(0);
}

// f2 restricted to the body rates, written from eq. (1): -J^-1 (w x J w).
Eigen::Vector3d f2w(const Eigen::Vector3d& J, const Eigen::Vector3d& w) {
  return -(w.cross(J.cwiseProduct(w))).cwiseQuotient(J);
}

TEST(Lipschitz, PaperAirframeAtOneRadPerSecondIsModelsValue) {
  const LipschitzBound b = lipschitz_M2(paper_airframe(), Eigen::Vector3d::Ones());
  EXPECT_NEAR(b.M2, 0.23798, 5e-6);  // MODEL.md 4a
  EXPECT_GE(b.M2, b.M2_nominal);
  EXPECT_LE(b.M2, b.M2_nominal * (1 + 1e-10));
}

TEST(Lipschitz, JacobianIsTheDerivativeOfF2) {
  const Eigen::Vector3d J(0.26, 0.35, 0.29), w(0.3, -0.7, 0.45);
  const Eigen::Matrix3d D = rate_jacobian(J, w);
  const double h = 1e-6;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d e = Eigen::Vector3d::Unit(k) * h;
    const Eigen::Vector3d column = (f2w(J, w + e) - f2w(J, w - e)) / (2 * h);
    EXPECT_LE((column - D.col(k)).cwiseAbs().maxCoeff(), 1e-9) << k;
  }
}

TEST(Lipschitz, VertexBoundCoversADenseSamplingOfTheBox) {
  const Airframe a = paper_airframe();
  for (const Eigen::Vector3d& rates : {Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(0.3, 0.8, 0.5),
                                      Eigen::Vector3d(2.0, 0.1, 0.7)}) {
    const LipschitzBound b = lipschitz_M2(a, rates);
    double sampled = 0.0;
    const int n = 40;
    for (int i = 0; i <= n; ++i) {
      for (int j = 0; j <= n; ++j) {
        for (int k = 0; k <= n; ++k) {
          const Eigen::Vector3d w(rates(0) * (2.0 * i / n - 1), rates(1) * (2.0 * j / n - 1),
                                  rates(2) * (2.0 * k / n - 1));
          sampled = std::max(sampled, sigma_max_sq(rate_jacobian(a.inertia, w)));
        }
      }
    }
    // The grid contains the vertices, where the maximum is: equal up to rounding.
    EXPECT_LE(sampled, b.M2) << rates.transpose();
    EXPECT_GE(sampled, b.M2 * (1 - 1e-11)) << rates.transpose();  // rounded up by ~1e-12
  }
}

TEST(Lipschitz, BoundsTheDifferenceQuotientOfF2InTheBox) {
  const Airframe a = paper_airframe();
  const Eigen::Vector3d rates(0.4, 0.6, 0.9);
  const LipschitzBound b = lipschitz_M2(a, rates);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double worst = 0.0;
  for (int trial = 0; trial < 20000; ++trial) {
    Eigen::Vector3d x, y;
    for (int i = 0; i < 3; ++i) {
      x(i) = rates(i) * u(rng);
      y(i) = rates(i) * u(rng);
    }
    const double ratio = (f2w(a.inertia, x) - f2w(a.inertia, y)).squaredNorm() / (x - y).squaredNorm();
    worst = std::max(worst, ratio);
  }
  EXPECT_LE(worst, b.M2);
  EXPECT_GE(worst, 0.5 * b.M2);  // random pairs come within a factor 2 of the supremum
}

TEST(Lipschitz, SymmetricAirframeHasNoCoupling) {
  Airframe a = paper_airframe();
  a.inertia << 0.3, 0.3, 0.3;  // a1 = a2 = a3 = 0 exactly: f2 = 0
  EXPECT_EQ(lipschitz_M2(a, Eigen::Vector3d(1, 2, 3)).M2, 0.0);
}

TEST(Lipschitz, AxisymmetricClosedForm) {
  // Jxx = Jyy: a3 = 0 and a2 = -a1 = a, so at a vertex D = a [[0,-r,-q],[r,0,p],[0,0,0]] and
  // D^T D has the eigenvalues of a^2 [[r^2, 0, p r], [0, r^2, q r], [p r, q r, p^2 + q^2]]:
  // the largest is a^2 (r^2 + p^2 + q^2) (check: (p, q, r) is an eigenvector).
  Airframe a = paper_airframe();
  a.inertia << 0.2, 0.2, 0.35;
  const double coef = (0.35 - 0.2) / 0.2;
  const Eigen::Vector3d w(0.4, 0.7, 1.1);
  const double exact = coef * coef * w.squaredNorm();
  const double M2 = lipschitz_M2(a, w).M2;
  EXPECT_GE(M2, exact * (1 - 1e-15));  // an upper bound
  EXPECT_LE(M2, exact * (1 + 1e-11));  // rounded up by about 1e-12 relative
}

TEST(Lipschitz, RatesMustBePositive) {
  EXPECT_THROW(lipschitz_M2(paper_airframe(), Eigen::Vector3d(1, 0, 1)), InputError);
}

TEST(Lipschitz, LoaderDerivesM1ZeroAndM2) {
  nlohmann::json doc = {{"airframe", {{"mass", 8}, {"inertia", {0.26, 0.35, 0.29}}}},
                        {"lmi", {{"lipschitz", {{"rates", {1, 1, 1}}}}}}};
  const Problem p = problem_from_json(doc);
  EXPECT_EQ(p.lmi.M1, 0.0);
  EXPECT_EQ(p.lmi.M2, lipschitz_M2(paper_airframe(), Eigen::Vector3d::Ones()).M2);
  ASSERT_TRUE(p.lmi.rate_box.has_value());
  EXPECT_EQ(*p.lmi.rate_box, Eigen::Vector3d::Ones());
}

TEST(Lipschitz, ZeroM1AndM2AreValidData) {
  nlohmann::json doc = {{"airframe", {{"mass", 8}, {"inertia", {0.26, 0.35, 0.29}}}},
                        {"lmi", {{"M1", 0}, {"M2", 0}}}};
  const Problem p = problem_from_json(doc);
  EXPECT_EQ(p.lmi.M1, 0.0);
  EXPECT_EQ(p.lmi.M2, 0.0);
  EXPECT_FALSE(p.lmi.rate_box.has_value());
}

}  // namespace
}  // namespace helisynth
