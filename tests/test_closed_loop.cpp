// Closed loop of MODEL.md sections 1-5. Every expected number comes from an independent route:
// finite differences and AutoDiff for the derivatives of alpha (12), closed-form plant
// solutions and conservation laws for (1), the exact zero solution of the error system (7),
// and the Lyapunov identity behind eq. (21) evaluated from the recorded trajectory.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <sys/wait.h>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "helisynth/closed_loop.hpp"
#include "helisynth/error.hpp"
#include "helisynth/problem.hpp"
#include "support/cli.hpp"

namespace helisynth {
namespace {

using Vec4 = Eigen::Vector4d;
using Mat4 = Eigen::Matrix4d;
using State8 = Eigen::Matrix<double, 8, 1>;

// MODEL.md section 6 as printed: h(0) = 5, observer start zero, the published gains.
ClosedLoopSpec paper_spec() {
  ClosedLoopSpec spec;
  spec.airframe.mass = 8.0;
  spec.airframe.gravity = 9.81;
  spec.airframe.inertia << 0.26, 0.35, 0.29;
  spec.controller.law = Law::Blf;
  spec.controller.k1 = 2.0;
  spec.controller.k2 = 1.5;
  spec.controller.kb1 << 1.0, 0.5, 0.5, 0.5;
  spec.controller.kb2 << 0.8, 0.3, 0.3, 0.8;
  Scenario& sc = spec.scenario;
  sc.reference[0] = {6.0, 0.0, 0.0, 0.0};
  sc.reference[1] = {0.0, 0.25, 0.5, 0.0};
  sc.reference[2] = {0.0, 0.2, 0.3, 0.0};
  sc.reference[3] = {0.0, 0.6, 0.4, 0.0};
  sc.initial_state << 5.0, 0.3, 0.15, 0.4, 0.0, 0.8, 0.3, 1.0;
  sc.observer_init = ObserverInit::Zero;
  sc.horizon = 20.0;
  sc.step = 1e-3;
  spec.L1 = 1.3839 * Mat4::Identity();
  spec.L2 = 2.1097 * Mat4::Identity();
  spec.eps1 = 1.0;
  spec.eps2 = 1.0;
  return spec;
}

// problems/paper-gains-replay.json: h(0) = 5.2, observer start alpha, RK4 step 5e-4.
ClosedLoopSpec replay_spec() {
  ClosedLoopSpec spec = paper_spec();
  spec.scenario.initial_state(0) = 5.2;
  spec.scenario.observer_init = ObserverInit::Alpha;
  spec.scenario.step = 5e-4;
  return spec;
}

Mat4 f1_matrix(const Vec4& x1) {
  const double sp = std::sin(x1(1)), cp = std::cos(x1(1));
  const double tt = std::tan(x1(2)), ct = std::cos(x1(2));
  Mat4 F = Mat4::Zero();
  F(0, 0) = 1.0;
  F.block<3, 3>(1, 1) << 1.0, sp * tt, cp * tt, 0.0, cp, -sp, 0.0, sp / ct, cp / ct;
  return F;
}

std::vector<Sample> record(const ClosedLoopSpec& spec, const SimulationSettings& set,
                           SimulationSummary* summary = nullptr) {
  std::vector<Sample> out;
  const SimulationSummary s = simulate(spec, set, [&out](const Sample& x) { out.push_back(x); });
  if (summary != nullptr) *summary = s;
  return out;
}

Eigen::Matrix<double, 16, 1> full_state(const Sample& s) {
  Eigen::Matrix<double, 16, 1> y;
  y << s.x1, s.x2, s.x1hat, s.x2hat;
  return y;
}

// ---------------------------------------------------------------------------------------------
// (1) Derivatives of alpha, eq. (12).

struct AlphaPoint {
  Law law;
  Vec4 x1;
  double t;
};

std::vector<AlphaPoint> alpha_points() {
  std::vector<AlphaPoint> pts;
  for (Law law : {Law::Blf, Law::Quadratic}) {
    pts.push_back({law, Vec4(5.2, 0.3, 0.15, 0.4), 0.0});
    pts.push_back({law, Vec4(6.4, -0.2, 0.25, -0.3), 1.7});
    pts.push_back({law, Vec4(5.9, 0.1, -0.35, 0.65), 7.3});
  }
  return pts;
}

TEST(VirtualControl, HandDerivationMatchesAutoDiff) {
  const ClosedLoopSpec spec = paper_spec();
  for (const AlphaPoint& p : alpha_points()) {
    const ReferenceSample ref = reference_at(spec.scenario, p.t);
    const VirtualControl hand = virtual_control(spec, p.law, p.x1, ref);
    const VirtualControl ad = virtual_control_autodiff(spec, p.law, p.x1, ref);
    const double scale = 1.0 + ad.dalpha_dx1.cwiseAbs().maxCoeff();
    EXPECT_LE((hand.alpha - ad.alpha).cwiseAbs().maxCoeff(), 1e-12 * scale);
    EXPECT_LE((hand.dalpha_dx1 - ad.dalpha_dx1).cwiseAbs().maxCoeff(), 1e-12 * scale);
    EXPECT_LE((hand.dalpha_dt - ad.dalpha_dt).cwiseAbs().maxCoeff(), 1e-12 * scale);
  }
}

TEST(VirtualControl, AutoDiffMatchesCentralDifferences) {
  const ClosedLoopSpec spec = paper_spec();
  const double h = 1e-6;
  for (const AlphaPoint& p : alpha_points()) {
    const ReferenceSample ref = reference_at(spec.scenario, p.t);
    const VirtualControl ad = virtual_control_autodiff(spec, p.law, p.x1, ref);
    const double scale = 1.0 + ad.dalpha_dx1.cwiseAbs().maxCoeff();
    for (int j = 0; j < 4; ++j) {
      Vec4 xp = p.x1, xm = p.x1;
      xp(j) += h;
      xm(j) -= h;
      const Vec4 fd = (virtual_control_autodiff(spec, p.law, xp, ref).alpha -
                       virtual_control_autodiff(spec, p.law, xm, ref).alpha) /
                      (2.0 * h);
      EXPECT_LE((fd - ad.dalpha_dx1.col(j)).cwiseAbs().maxCoeff(), 1e-6 * scale) << "column " << j;
    }
    // The reference part of alphadot is d/dt alpha(x1, xd(t), xd'(t)) at frozen x1.
    const Vec4 fd_t =
        (virtual_control_autodiff(spec, p.law, p.x1, reference_at(spec.scenario, p.t + h)).alpha -
         virtual_control_autodiff(spec, p.law, p.x1, reference_at(spec.scenario, p.t - h)).alpha) /
        (2.0 * h);
    EXPECT_LE((fd_t - ad.dalpha_dt).cwiseAbs().maxCoeff(), 1e-6 * scale);
  }
}

TEST(VirtualControl, ReferenceDerivativesAreClosedForm) {
  const Scenario sc = paper_spec().scenario;
  const double t = 3.1, h = 1e-5;
  const ReferenceSample r = reference_at(sc, t);
  const ReferenceSample rp = reference_at(sc, t + h), rm = reference_at(sc, t - h);
  EXPECT_LE(((rp.xd - rm.xd) / (2 * h) - r.xd_dot).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LE(((rp.xd_dot - rm.xd_dot) / (2 * h) - r.xd_ddot).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_DOUBLE_EQ(r.xd(0), 6.0);
  EXPECT_DOUBLE_EQ(r.xd(3), 0.6 * std::sin(0.4 * t));
}

// ---------------------------------------------------------------------------------------------
// (2) Plant (1).

TEST(Plant, ThrustBalancingGravityKeepsVerticalSpeed) {
  const Airframe a = paper_spec().airframe;
  State8 x;
  x << 5.0, 0.2, -0.1, 0.7, 0.3, 0.0, 0.0, 0.0;
  const double Tm = a.mass * a.gravity / (std::cos(0.2) * std::cos(-0.1));
  const State8 dx = plant_rhs(a, x, Tm, Eigen::Vector3d::Zero());
  EXPECT_DOUBLE_EQ(dx(0), 0.3);
  EXPECT_NEAR(dx(4), 0.0, 1e-14);
  EXPECT_EQ(dx.segment<3>(1).cwiseAbs().maxCoeff(), 0.0);  // w = 0: no Euler rates
  EXPECT_EQ(dx.tail<3>().cwiseAbs().maxCoeff(), 0.0);
}

TEST(Plant, FreeFallAcceleratesAtG) {
  const Airframe a = paper_spec().airframe;
  State8 x = State8::Zero();
  x(4) = -1.5;
  const State8 dx = plant_rhs(a, x, 0.0, Eigen::Vector3d::Zero());
  EXPECT_DOUBLE_EQ(dx(0), -1.5);
  EXPECT_DOUBLE_EQ(dx(4), -a.gravity);
}

TEST(Plant, SpinAboutAPrincipalAxisIsSteady) {
  const Airframe a = paper_spec().airframe;
  for (int axis = 0; axis < 3; ++axis) {
    State8 x = State8::Zero();
    x(5 + axis) = 1.3;
    const State8 dx = plant_rhs(a, x, 0.0, Eigen::Vector3d::Zero());
    EXPECT_EQ(dx.tail<3>().cwiseAbs().maxCoeff(), 0.0) << "axis " << axis;
    // At level attitude H(Omega) = I: the Euler rates are the body rates.
    EXPECT_DOUBLE_EQ(dx(1 + axis), 1.3);
  }
}

// ZYX Euler angles, body to inertial: R = Rz(psi) Ry(theta) Rx(phi) - the convention whose
// kinematics Omega' = H(Omega) w eq. (1) prints.
Eigen::Matrix3d body_to_inertial(double phi, double theta, double psi) {
  return (Eigen::AngleAxisd(psi, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(phi, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

TEST(Plant, TorqueFreeMotionConservesEnergyAndInertialAngularMomentum) {
  const Airframe a = paper_spec().airframe;
  const Eigen::Vector3d J = a.inertia;
  State8 x;
  x << 5.0, 0.3, 0.15, 0.4, 0.0, 0.8, 0.3, 1.0;
  const double Tm = a.mass * a.gravity;  // irrelevant to the rotation
  auto energy = [&](const State8& s) { return 0.5 * s.tail<3>().dot(J.cwiseProduct(s.tail<3>())); };
  auto momentum = [&](const State8& s) {
    return Eigen::Vector3d(body_to_inertial(s(1), s(2), s(3)) * J.cwiseProduct(s.tail<3>()));
  };
  const double E0 = energy(x);
  const Eigen::Vector3d L0 = momentum(x);
  const double h = 1e-3;
  for (int k = 0; k < 1000; ++k) {  // 1 s of the test's own RK4
    const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
    const State8 k1 = plant_rhs(a, x, Tm, zero);
    const State8 k2 = plant_rhs(a, x + 0.5 * h * k1, Tm, zero);
    const State8 k3 = plant_rhs(a, x + 0.5 * h * k2, Tm, zero);
    const State8 k4 = plant_rhs(a, x + h * k3, Tm, zero);
    x += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  EXPECT_NEAR(energy(x), E0, 1e-10);
  EXPECT_LE((momentum(x) - L0).norm(), 1e-10);
  EXPECT_GT((x.tail<3>() - Eigen::Vector3d(0.8, 0.3, 1.0)).norm(), 1e-2);  // it did tumble
}

// ---------------------------------------------------------------------------------------------
// (3) Integrators.

TEST(Integrators, Rk4AgreesWithDopri5OnThePaperScenario) {
  for (Law law : {Law::Blf, Law::Quadratic}) {
    ClosedLoopSpec spec = replay_spec();
    spec.scenario.horizon = 2.0;  // mid-transient: states are O(1), not converged
    SimulationSettings rk4;
    rk4.law = law;
    rk4.integrator = Integrator::Rk4;
    rk4.step = 1e-4;
    rk4.rtol = 1e-6;
    rk4.atol = 1e-8;
    SimulationSettings dp;
    dp.law = law;
    dp.integrator = Integrator::Dopri5;
    dp.rtol = 1e-9;
    dp.atol = 1e-12;
    const std::vector<Sample> a = record(spec, rk4);
    const std::vector<Sample> b = record(spec, dp);
    ASSERT_DOUBLE_EQ(a.back().t, 2.0);
    ASSERT_DOUBLE_EQ(b.back().t, 2.0);
    EXPECT_LE((full_state(a.back()) - full_state(b.back())).cwiseAbs().maxCoeff(), 1e-6)
        << to_string(law);
    EXPECT_LE((a.back().u - b.back().u).cwiseAbs().maxCoeff(), 1e-6) << to_string(law);
  }
}

TEST(Integrators, Rk4IsFourthOrder) {
  ClosedLoopSpec spec = replay_spec();
  spec.scenario.horizon = 1.0;
  SimulationSettings set;
  set.law = Law::Quadratic;  // smooth everywhere, no barrier stiffness
  set.integrator = Integrator::Rk4;
  set.rtol = set.atol = 0.5;  // the step-doubling check is not what this measures
  std::vector<Eigen::Matrix<double, 16, 1>> end;
  for (double h : {0.02, 0.01, 0.005}) {
    set.step = h;
    end.push_back(full_state(record(spec, set).back()));
  }
  const double order = std::log2((end[0] - end[1]).norm() / (end[1] - end[2]).norm());
  EXPECT_NEAR(order, 4.0, 0.3);
}

TEST(Integrators, Dopri5MeetsItsTolerance) {
  ClosedLoopSpec spec = replay_spec();
  spec.scenario.horizon = 2.0;
  SimulationSettings loose, tight;
  loose.integrator = tight.integrator = Integrator::Dopri5;
  loose.rtol = 1e-6;
  loose.atol = 1e-9;
  tight.rtol = 1e-11;
  tight.atol = 1e-13;
  SimulationSummary sl, st;
  const auto a = record(spec, loose, &sl);
  const auto b = record(spec, tight, &st);
  EXPECT_LE((full_state(a.back()) - full_state(b.back())).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_LT(sl.integration.steps, st.integration.steps);
  EXPECT_LE(sl.integration.max_error_estimate, 1.0);
  EXPECT_GT(sl.integration.max_error_estimate, 0.0);
}

// ---------------------------------------------------------------------------------------------
// (4) Observer (6): with xhat(0) = x(0) the error system (7) has the zero solution.

TEST(Observer, ExactStartStaysExact) {
  for (const double gain : {0.0, 1.0}) {
    ClosedLoopSpec spec = replay_spec();
    spec.scenario.horizon = 5.0;
    spec.scenario.observer_init = ObserverInit::Explicit;
    spec.scenario.x1hat0 = spec.scenario.initial_state.head<4>();
    spec.scenario.x2hat0 = spec.scenario.initial_state.tail<4>();
    spec.L1 *= gain;
    spec.L2 *= gain;
    SimulationSettings set;
    set.law = Law::Quadratic;  // x2hat(0) = x2(0) puts e2(0) outside kb2; the law must still run
    double worst = 0.0;
    for (const Sample& s : record(spec, set)) {
      worst = std::max(worst, (s.x1 - s.x1hat).cwiseAbs().maxCoeff());
      worst = std::max(worst, (s.x2 - s.x2hat).cwiseAbs().maxCoeff());
    }
    EXPECT_LE(worst, 1e-12) << "gain " << gain;
  }
}

TEST(Observer, ErrorDecaysFromAZeroStart) {
  ClosedLoopSpec spec = replay_spec();
  spec.scenario.observer_init = ObserverInit::Zero;
  SimulationSettings set;
  set.law = Law::Quadratic;
  const SimulationSummary s = simulate(spec, set);
  EXPECT_LE(s.final_abs_x2til.maxCoeff(), 1e-4);
}

// ---------------------------------------------------------------------------------------------
// (5) The Lyapunov derivative of section 5, from the trajectory.

struct Lyapunov {
  double V2 = 0.0;
  double bound = 0.0;     // -k1 e1'Theta1 e1 - k2 e2'Theta3 e2 + (1/(2eps1)+1/(2eps2))|x2til|^2
  double identity = 0.0;  // the exact V2' that the [decision] law implies
};

Lyapunov lyapunov_at(const ClosedLoopSpec& spec, Law law, const Sample& s) {
  const Vec4& kb1 = spec.controller.kb1;
  const Vec4& kb2 = spec.controller.kb2;
  const bool blf = law == Law::Blf;
  Lyapunov out;
  Vec4 th1e1, th3e2;
  for (int i = 0; i < 4; ++i) {
    const double g1 = kb1(i) * kb1(i) - s.e1(i) * s.e1(i);
    const double g2 = kb2(i) * kb2(i) - s.e2(i) * s.e2(i);
    out.V2 += blf ? 0.5 * std::log(kb1(i) * kb1(i) / g1) + 0.5 * std::log(kb2(i) * kb2(i) / g2)
                  : 0.5 * (s.e1(i) * s.e1(i) + s.e2(i) * s.e2(i));
    th1e1(i) = blf ? s.e1(i) / g1 : s.e1(i);
    th3e2(i) = blf ? s.e2(i) / g2 : s.e2(i);
  }
  const Vec4 x2til = s.x2 - s.x2hat;
  const Mat4 F = f1_matrix(s.x1);
  const Mat4 A =
      virtual_control(spec, law, s.x1, reference_at(spec.scenario, s.t)).dalpha_dx1 * F;
  const double k1 = spec.controller.k1, k2 = spec.controller.k2;
  const double quad = -k1 * s.e1.dot(th1e1) - k2 * s.e2.dot(th3e2);
  out.bound = quad + (0.5 / spec.eps1 + 0.5 / spec.eps2) * x2til.squaredNorm();
  // V2' = V1' + e2'Theta3 e2' with the cross terms e1'Theta1 f1 e2 cancelled by the law;
  // the bound follows by Young on the two x2til terms.
  out.identity = quad - 0.5 * spec.eps1 * (F.transpose() * th1e1).squaredNorm() +
                 th1e1.dot(F * x2til) - 0.5 * spec.eps2 * (A.transpose() * th3e2).squaredNorm() -
                 th3e2.dot(A * x2til);
  return out;
}

// V2' from the recorded V2(t) by the fourth-order central difference, against the bound and
// the identity. The step is fine enough that the fast barrier modes (|lambda| ~ 3e3 1/s) are
// resolved by the difference quotient, not only by the integrator; in the first 5 ms (the
// boundary layer after e2(0) = 0) the quotient's truncation error still dominates, and it
// shrinks there by about 10x per halved step, so that stretch is held to a looser tolerance.
void check_lyapunov(ClosedLoopSpec spec, Law law) {
  spec.scenario.horizon = 2.0;
  spec.scenario.step = 1e-4;
  SimulationSettings set;
  set.law = law;
  set.rtol = 1e-11;  // the difference quotient below sees the dense output's error
  set.atol = 1e-13;
  SimulationSummary summary;
  const std::vector<Sample> samples = record(spec, set, &summary);
  ASSERT_TRUE(summary.constraints_held || law == Law::Quadratic);
  std::vector<Lyapunov> l;
  for (const Sample& s : samples) l.push_back(lyapunov_at(spec, law, s));
  const double h = spec.scenario.step;
  const std::size_t layer = 50;  // 5 ms
  double worst_bound = -1e300, worst_identity = 0.0, worst_layer = 0.0;
  for (std::size_t k = 2; k + 2 < l.size(); ++k) {
    const double dV =
        (-l[k + 2].V2 + 8.0 * l[k + 1].V2 - 8.0 * l[k - 1].V2 + l[k - 2].V2) / (12.0 * h);
    const double scale = 1.0 + std::abs(l[k].identity);
    const double mismatch = std::abs(dV - l[k].identity) / scale;
    worst_bound = std::max(worst_bound, (dV - l[k].bound) / scale);
    if (k < layer) {
      worst_layer = std::max(worst_layer, mismatch);
    } else {
      worst_identity = std::max(worst_identity, mismatch);
    }
  }
  EXPECT_LE(worst_bound, 1e-6) << to_string(law);
  EXPECT_LE(worst_identity, 1e-6) << to_string(law);
  EXPECT_LE(worst_layer, 1e-3) << to_string(law);
}

TEST(Lyapunov, DerivativeAlongBlfRunSatisfiesTheBound) { check_lyapunov(replay_spec(), Law::Blf); }

TEST(Lyapunov, QuadraticBaselineSatisfiesItsBound) {
  check_lyapunov(replay_spec(), Law::Quadratic);
}

// ---------------------------------------------------------------------------------------------
// (6) Assumption 1 on the printed paper scenario.

TEST(Assumption1, PrintedPaperScenarioFailsAtTimeZeroOnAltitude) {
  const SimulationSummary s = simulate(paper_spec(), SimulationSettings{});
  EXPECT_FALSE(s.constraints_held);
  ASSERT_TRUE(s.failure.has_value());
  EXPECT_EQ(s.failure->time, 0.0);
  EXPECT_EQ(s.failure->channel, "h");
  EXPECT_NE(s.failure->reason.find("Assumption 1"), std::string::npos) << s.failure->reason;
  EXPECT_EQ(s.failure->kind, FailureKind::Assumption);
  EXPECT_EQ(s.integration.steps, 0);
  EXPECT_DOUBLE_EQ(s.max_e1_ratio(0), 1.0);  // |5 - 6| / 1
}

TEST(Assumption1, NamedEvenWhenTheAlphaStartIsNotFinite) {
  // |e1_h(0)| = kb1_h exactly makes Theta1 infinite, so x2hat(0) = alpha(0) is not finite;
  // the failure is still Assumption 1 on h, not a non-finite state.
  ClosedLoopSpec spec = paper_spec();
  spec.scenario.observer_init = ObserverInit::Alpha;
  const SimulationSummary s = simulate(spec, SimulationSettings{});
  ASSERT_TRUE(s.failure.has_value());
  EXPECT_EQ(s.failure->kind, FailureKind::Assumption);
  EXPECT_EQ(s.failure->channel, "h");
  EXPECT_NE(s.failure->reason.find("Assumption 1"), std::string::npos) << s.failure->reason;
}

TEST(Assumption1, QuadraticLawRecordsItAndRunsOn) {
  SimulationSettings set;
  set.law = Law::Quadratic;
  const SimulationSummary s = simulate(paper_spec(), set);
  EXPECT_FALSE(s.constraints_held);
  ASSERT_TRUE(s.failure.has_value());
  EXPECT_EQ(s.failure->time, 0.0);
  EXPECT_EQ(s.failure->channel, "h");
  EXPECT_EQ(s.samples, 20001);  // measured, not enforced: it runs on
  EXPECT_DOUBLE_EQ(s.t_end, 20.0);
}

TEST(Assumption1, ZeroObserverStartPutsE2OutsideItsBound) {
  // h(0) = 5.2 cures e1; with x2hat(0) = 0, e2(0) = -alpha(0) and alpha_h(0) =
  // k1*0.8 + (1/2)*0.8/(1 - 0.64) = 2.7111 > kb2_h = 0.8.
  ClosedLoopSpec spec = replay_spec();
  spec.scenario.observer_init = ObserverInit::Zero;
  const SimulationSummary s = simulate(spec, SimulationSettings{});
  ASSERT_TRUE(s.failure.has_value());
  EXPECT_EQ(s.failure->time, 0.0);
  EXPECT_EQ(s.failure->channel, "v");
  EXPECT_NEAR(s.max_e2_ratio(0), (2.0 * 0.8 + 0.5 * 0.8 / 0.36) / 0.8, 1e-12);
}

// ---------------------------------------------------------------------------------------------
// (7) Scenarios that hold their constraints, and the quadratic baseline on them.

TEST(Constraints, PaperGainsReplayHoldsUnderBlfAndNotUnderQuadratic) {
  const ClosedLoopSpec spec = replay_spec();
  const SimulationSummary blf = simulate(spec, SimulationSettings{});
  EXPECT_TRUE(blf.constraints_held);
  EXPECT_FALSE(blf.failure.has_value());
  EXPECT_EQ(blf.samples, 40001);
  EXPECT_LT(blf.max_e1_ratio.maxCoeff(), 0.9);
  EXPECT_LT(blf.max_e2_ratio.maxCoeff(), 0.5);
  EXPECT_LT(blf.final_abs_e1.maxCoeff(), 1e-4);
  EXPECT_LT(blf.final_abs_x2til.maxCoeff(), 1e-4);

  SimulationSettings q;
  q.law = Law::Quadratic;
  const SimulationSummary quad = simulate(spec, q);
  EXPECT_FALSE(quad.constraints_held);
  EXPECT_DOUBLE_EQ(quad.t_end, 20.0);  // measured, not enforced: it runs on
  EXPECT_GT(quad.max_e1_ratio(3), 1.0);
  ASSERT_TRUE(quad.failure.has_value());
  EXPECT_EQ(quad.failure->channel, "psi");
  EXPECT_GT(quad.failure->time, 0.0);
}

TEST(Constraints, FasterObserverHoldsAtTheDefaultStep) {
  ClosedLoopSpec spec = paper_spec();
  spec.scenario.initial_state << 5.5, 0.3, 0.15, 0.3, 0.0, 0.8, 0.3, 1.0;
  spec.scenario.observer_init = ObserverInit::Alpha;
  spec.L1 = 5.0 * Mat4::Identity();
  spec.L2 = 10.0 * Mat4::Identity();
  const SimulationSummary blf = simulate(spec, SimulationSettings{});
  EXPECT_TRUE(blf.constraints_held) << to_json(blf).dump();
  EXPECT_EQ(blf.samples, 20001);
  SimulationSettings q;
  q.law = Law::Quadratic;
  const SimulationSummary quad = simulate(spec, q);
  EXPECT_FALSE(quad.constraints_held);
  EXPECT_GT(std::max(quad.max_e1_ratio.maxCoeff(), quad.max_e2_ratio.maxCoeff()), 1.0);
}

TEST(Constraints, Rk4AtThePrintedStepGivesNoVerdict) {
  // At the printed 1 ms step the barrier terms make the loop stiff (|lambda| ~ 3e3 1/s near
  // t = 0.1 s, beyond RK4's stability limit 2.785/h): fixed-step RK4 used to report an e2
  // violation there that the adaptive integrator does not see. Its step-doubling check now
  // refuses to give a verdict instead.
  ClosedLoopSpec spec = replay_spec();
  spec.scenario.step = 1e-3;
  SimulationSettings rk4;
  rk4.integrator = Integrator::Rk4;
  rk4.rtol = 1e-6;
  rk4.atol = 1e-8;
  const SimulationSummary s = simulate(spec, rk4);
  ASSERT_TRUE(s.failure.has_value());
  EXPECT_EQ(s.failure->kind, FailureKind::Integration);
  EXPECT_FALSE(decided(s));
  EXPECT_NE(s.failure->reason.find("use a smaller step"), std::string::npos) << s.failure->reason;
  EXPECT_GT(s.integration.max_error_estimate, 1.0);
  const SimulationSummary adaptive = simulate(spec, SimulationSettings{});
  EXPECT_TRUE(adaptive.constraints_held) << to_json(adaptive).dump();
}

TEST(Constraints, FirstViolationIsLocatedOnTheDenseOutput) {
  // The quadratic baseline leaves |e1_psi| < kb1_psi = 0.5 early in the replay. The reported
  // time is where |e1_psi| first reaches 0.5, located on the dense output, so it does not
  // depend on where the samples fall; the samples either side of it lie on either side of the
  // bound.
  ClosedLoopSpec spec = replay_spec();
  spec.scenario.horizon = 1.0;
  SimulationSettings q;
  q.law = Law::Quadratic;
  std::vector<double> times;
  for (double step : {2e-3, 1e-3, 5e-4}) {
    spec.scenario.step = step;
    SimulationSummary s;
    const std::vector<Sample> samples = record(spec, q, &s);
    ASSERT_TRUE(s.failure.has_value());
    EXPECT_EQ(s.failure->kind, FailureKind::Constraint);
    EXPECT_EQ(s.failure->channel, "psi");
    const double t = s.failure->time;
    for (const Sample& k : samples) {
      if (k.t < t) {
        EXPECT_LT(std::abs(k.e1(3)), 0.5) << k.t;
      } else if (k.t > t && k.t < t + 3 * step) {
        EXPECT_GE(std::abs(k.e1(3)), 0.5) << k.t;
      }
    }
    times.push_back(t);
  }
  EXPECT_NEAR(times[0], times[1], 1e-9);
  EXPECT_NEAR(times[1], times[2], 1e-9);
}

TEST(Constraints, DomainViolationStopsEitherLaw) {
  // A phi reference that sweeps past pi/2: cos(phi) cos(theta) reaches 0, where the thrust
  // cannot act upward. Nothing in the dynamics (1) is singular there (u1, not Tm, drives v), so
  // the integrator reaches the edge and the monitor stops the run under either law.
  for (Law law : {Law::Quadratic, Law::Blf}) {
    ClosedLoopSpec spec = replay_spec();
    spec.scenario.reference[1] = {0.0, 2.0, 1.0, 0.0};
    spec.controller.kb1(1) = 10.0;
    spec.controller.kb2(1) = 100.0;
    SimulationSettings set;
    set.law = law;
    const SimulationSummary s = simulate(spec, set);
    ASSERT_TRUE(s.failure.has_value()) << to_string(law);
    EXPECT_EQ(s.failure->kind, FailureKind::Plant) << s.failure->reason;
    EXPECT_EQ(s.failure->channel, "phi");
    EXPECT_LT(s.t_end, spec.scenario.horizon);
    EXPECT_FALSE(s.constraints_held);
  }
}

TEST(Constraints, StiffApproachToThetaHalfPiGivesNoVerdict) {
  // theta -> pi/2 is a singularity of H(Omega) (tan theta): the loop grows stiff without
  // bound and the explicit integrator's steps shrink with it. It must end without a verdict
  // at its step limit, not with a verdict it cannot back.
  ClosedLoopSpec spec = replay_spec();
  spec.scenario.reference[2] = {0.0, 2.0, 1.0, 0.0};
  spec.controller.kb1(2) = 10.0;
  spec.controller.kb2(2) = 100.0;
  SimulationSettings q;
  q.law = Law::Quadratic;
  q.max_steps = 50000;
  const SimulationSummary s = simulate(spec, q);
  ASSERT_TRUE(s.failure.has_value());
  EXPECT_FALSE(decided(s));
  EXPECT_NE(s.failure->reason.find("step limit"), std::string::npos) << s.failure->reason;
  EXPECT_EQ(s.integration.steps, 50000);
}

// ---------------------------------------------------------------------------------------------
// The certified rate box of lmi.lipschitz: x2 and x2hat must stay in it.

TEST(RateBox, RunStartingOutsideItFailsAtTimeZero) {
  ClosedLoopSpec spec = replay_spec();  // p(0) = 0.8
  spec.rate_box = Eigen::Vector3d(0.5, 2.0, 2.0);
  spec.scenario.observer_init = ObserverInit::Explicit;
  spec.scenario.x1hat0 = spec.scenario.initial_state.head<4>();
  spec.scenario.x2hat0 = spec.scenario.initial_state.tail<4>();
  const SimulationSummary s = simulate(spec, SimulationSettings{});
  ASSERT_TRUE(s.failure.has_value());
  EXPECT_EQ(s.failure->time, 0.0);
  EXPECT_EQ(s.failure->kind, FailureKind::Domain);
  EXPECT_EQ(s.failure->channel, "p");
  EXPECT_NE(s.failure->reason.find("left the certified domain: |p| = 0.8"), std::string::npos)
      << s.failure->reason;
}

TEST(RateBox, ObserverStateCountsToo) {
  // x2 = (0, 0.8, 0.3, 1) is inside, x2hat(0) = alpha(0) has p_hat = -1.33: outside.
  ClosedLoopSpec spec = replay_spec();
  spec.rate_box = Eigen::Vector3d(0.9, 0.9, 1.1);
  const SimulationSummary s = simulate(spec, SimulationSettings{});
  ASSERT_TRUE(s.failure.has_value());
  EXPECT_EQ(s.failure->time, 0.0);
  EXPECT_EQ(s.failure->kind, FailureKind::Domain);
  EXPECT_EQ(s.failure->channel, "p");
  EXPECT_NE(s.failure->reason.find("|phat|"), std::string::npos) << s.failure->reason;
}

TEST(RateBox, RatioIsReportedAndOneAtTheEdge) {
  // A box just large enough for the run: every ratio <= 1 and one of them close to it.
  ClosedLoopSpec spec = replay_spec();
  spec.rate_box = Eigen::Vector3d(100, 100, 100);
  const SimulationSummary wide = simulate(spec, SimulationSettings{});
  ASSERT_TRUE(wide.constraints_held);
  const Eigen::Vector3d peak = wide.max_rate_ratio * 100.0;  // max |w_i| over x2 and x2hat
  spec.rate_box = peak * (1 + 1e-9);
  const SimulationSummary tight = simulate(spec, SimulationSettings{});
  EXPECT_TRUE(tight.constraints_held) << to_json(tight).dump();
  EXPECT_LE(tight.max_rate_ratio.maxCoeff(), 1.0);
  EXPECT_GE(tight.max_rate_ratio.minCoeff(), 1.0 - 1e-8);
  (*spec.rate_box)(2) = peak(2) * (1 - 1e-3);
  const SimulationSummary out = simulate(spec, SimulationSettings{});
  ASSERT_TRUE(out.failure.has_value());
  EXPECT_EQ(out.failure->channel, "r");
  EXPECT_EQ(out.failure->kind, FailureKind::Domain);
}

// ---------------------------------------------------------------------------------------------
// Summary JSON and spec validation.

// max_lipschitz_ratio against the samples: F = f2(x2) - f2(x2hat) with f2 = (0, -J^-1 (w x Jw))
// written out here from eq. (1), over every sample after t = 0.
TEST(Summary, LipschitzRatioMatchesTheSamples) {
  ClosedLoopSpec spec = replay_spec();
  spec.M1 = 0.2;
  spec.M2 = 0.3;
  const Eigen::Vector3d J = spec.airframe.inertia;
  auto f2w = [&](const Eigen::Vector4d& x2) {
    const Eigen::Vector3d w = x2.tail<3>();
    const Eigen::Vector3d Jw = J.cwiseProduct(w);
    return Eigen::Vector3d(-(w.cross(Jw)).cwiseQuotient(J));
  };
  spec.scenario.step = 1e-4;  // samples dense enough that the checked steps add little
  double expected = 0.0;
  const SimulationSummary s = simulate(spec, SimulationSettings{}, [&](const Sample& k) {
    const double bound = 0.2 * (k.x1 - k.x1hat).squaredNorm() + 0.3 * (k.x2 - k.x2hat).squaredNorm();
    if (bound > 0.0) expected = std::max(expected, (f2w(k.x2) - f2w(k.x2hat)).squaredNorm() / bound);
  });
  ASSERT_TRUE(s.constraints_held);
  EXPECT_GT(expected, 0.0);
  // The summary's maximum runs over the samples and the integrator's own steps.
  EXPECT_GE(s.max_lipschitz_ratio, expected * (1 - 1e-12));
  EXPECT_LE(s.max_lipschitz_ratio, expected * (1 + 1e-3));
}

TEST(Summary, JsonHasExactlyTheDocumentedKeys) {
  const nlohmann::json j = to_json(simulate(paper_spec(), SimulationSettings{}));
  std::set<std::string> keys;
  for (auto it = j.begin(); it != j.end(); ++it) keys.insert(it.key());
  EXPECT_EQ(keys, (std::set<std::string>{"constraints_held", "max_e1_ratio", "max_e2_ratio",
                                         "max_abs_u", "final_abs_e1", "final_abs_x2til",
                                         "max_lipschitz_ratio", "max_rate_ratio", "max_attitude_ratio",
                                         "max_actuator_ratio", "t_end",
                                         "samples", "integration", "failure"}));
  std::set<std::string> integration;
  for (auto it = j["integration"].begin(); it != j["integration"].end(); ++it) integration.insert(it.key());
  EXPECT_EQ(integration, (std::set<std::string>{"method", "rtol", "atol", "step", "steps",
                                                "rejected_steps", "max_error_estimate", "arithmetic"}));
  EXPECT_EQ(j["integration"]["method"], "dopri5");
  EXPECT_EQ(j["integration"]["arithmetic"], "portable");
  // Read back; a summary that records no arithmetic was made with libm's functions.
  EXPECT_EQ(summary_from_json(j).integration.arithmetic, Arithmetic::Portable);
  nlohmann::json legacy = j;
  legacy["integration"].erase("arithmetic");
  EXPECT_EQ(summary_from_json(legacy).integration.arithmetic, Arithmetic::Libm);
  EXPECT_EQ(j["failure"]["kind"], "assumption");
  EXPECT_EQ(j["max_e1_ratio"].size(), 4u);
  EXPECT_EQ(j["failure"]["channel"], "h");
  EXPECT_EQ(j["failure"]["time"], 0.0);
  const nlohmann::json ok = to_json(simulate(replay_spec(), SimulationSettings{}));
  EXPECT_TRUE(ok["failure"].is_null());
  EXPECT_TRUE(ok["constraints_held"].get<bool>());
}

Problem paper_problem() {
  const ClosedLoopSpec spec = paper_spec();
  Problem p;
  p.airframe = spec.airframe;
  p.lmi.channels = 4;
  p.controller = spec.controller;
  p.scenario = spec.scenario;
  return p;
}

std::string error_path(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.path();
  }
  return "<no error>";
}

TEST(Spec, ValidatesWithJsonPaths) {
  const Problem p = paper_problem();
  const Eigen::MatrixXd I4 = Eigen::MatrixXd::Identity(4, 4);
  EXPECT_NO_THROW(make_closed_loop_spec(p, I4, I4, 1.0, 1.0));
  const Eigen::MatrixXd I3 = Eigen::MatrixXd::Identity(3, 3);
  EXPECT_EQ(error_path([&] { make_closed_loop_spec(p, I3, I4, 1, 1); }), "/gains/L1");
  Eigen::MatrixXd bad = I4;
  bad(1, 2) = std::nan("");
  EXPECT_EQ(error_path([&] { make_closed_loop_spec(p, I4, bad, 1, 1); }), "/gains/L2/1/2");
  EXPECT_EQ(error_path([&] { make_closed_loop_spec(p, I4, I4, 0.0, 1); }), "/lmi/epsilon/0");
  Problem no_controller = p;
  no_controller.controller.reset();
  EXPECT_EQ(error_path([&] { make_closed_loop_spec(no_controller, I4, I4, 1, 1); }), "/controller");
  Problem no_scenario = p;
  no_scenario.scenario.reset();
  EXPECT_EQ(error_path([&] { make_closed_loop_spec(no_scenario, I4, I4, 1, 1); }), "/scenario");
}

// ---------------------------------------------------------------------------------------------
// The bundled problem files, through the real loader.

std::string source_path(const std::string& rel) {
  return std::string(HELISYNTH_SOURCE_DIR) + "/" + rel;
}

ClosedLoopSpec spec_from_file(const std::string& rel) {
  const Problem p = load_problem_file(source_path(rel));
  return make_closed_loop_spec(p, p.gains->L1, p.gains->L2, p.lmi.epsilon[0].value,
                               p.lmi.epsilon[1].value);
}

TEST(ProblemFiles, PrintedPaperFailsAssumption1OnAltitude) {
  const SimulationSummary s = simulate(spec_from_file("problems/aerospace2023.json"), {});
  ASSERT_TRUE(s.failure.has_value());
  EXPECT_EQ(s.failure->channel, "h");
  EXPECT_EQ(s.failure->time, 0.0);
}

TEST(ProblemFiles, PaperGainsReplayHoldsEveryConstraint) {
  const ClosedLoopSpec spec = spec_from_file("problems/paper-gains-replay.json");
  const SimulationSummary s = simulate(spec, {});
  EXPECT_TRUE(s.constraints_held) << to_json(s).dump();
  const ClosedLoopSpec mine = replay_spec();
  EXPECT_EQ(spec.scenario.initial_state, mine.scenario.initial_state);
  EXPECT_EQ(spec.scenario.step, mine.scenario.step);
  EXPECT_EQ(spec.L1, mine.L1);
  EXPECT_EQ(spec.L2, mine.L2);
}

#ifdef HELISYNTH_BINARY
using test::run_status;

// Work and output are bounded: the step limit ends a run without a verdict (exit 3), and a CSV
// whose estimated size (rows x 42 columns x 24 bytes) exceeds --max-csv-mb is refused before
// anything is written (paper-gains-replay.json: 40,001 rows, about 40 MB).
TEST(Cli, SimulateBoundsWorkAndOutput) {
  const std::string dir = ::testing::TempDir();
  const std::string csv = dir + "/bounded.csv", err = dir + "/bounded.err";
  std::remove(csv.c_str());
  EXPECT_EQ(run_status("simulate " + source_path("problems/paper-gains-replay.json") +
                    " --max-steps 100 >/dev/null 2>" + err),
            3);
  std::stringstream text;
  text << std::ifstream(err).rdbuf();
  EXPECT_NE(text.str().find("integration stopped after 100 steps"), std::string::npos) << text.str();
  EXPECT_EQ(run_status("simulate " + source_path("problems/paper-gains-replay.json") + " --csv " + csv +
                    " --max-csv-mb 10 >/dev/null 2>" + err),
            2);
  std::stringstream refused;
  refused << std::ifstream(err).rdbuf();
  EXPECT_NE(refused.str().find("the CSV would have 40002 rows, up to 40 MB, above --max-csv-mb 10"),
            std::string::npos)
      << refused.str();
  std::ifstream none(csv);
  EXPECT_FALSE(none.good());
}

TEST(Cli, SimulateWritesCsvAndJsonAndExitCodes) {
  const std::string dir = ::testing::TempDir();
  const std::string csv = dir + "/replay.csv", json = dir + "/replay.json";
  std::remove(csv.c_str());
  EXPECT_EQ(run_status("simulate " + source_path("problems/paper-gains-replay.json") +
                    " --json --csv " + csv + " > " + json + " 2>/dev/null"),
            0);
  std::ifstream in(csv);
  std::string header, line;
  std::getline(in, header);
  EXPECT_EQ(std::count(header.begin(), header.end(), ','), 41);
  std::size_t rows = 0;
  while (std::getline(in, line)) ++rows;
  std::ifstream js(json);
  const nlohmann::json summary = nlohmann::json::parse(js);
  EXPECT_TRUE(summary["constraints_held"].get<bool>());
  EXPECT_EQ(rows, summary["samples"].get<std::size_t>());

  EXPECT_EQ(
      run_status("simulate " + source_path("problems/aerospace2023.json") + " >/dev/null 2>&1"), 1);
  EXPECT_EQ(run_status("simulate " + source_path("problems/paper-gains-replay.json") +
                    " --law quadratic >/dev/null 2>&1"),
            1);
  // rk4 at 1 ms: no verdict, exit 3.
  EXPECT_EQ(run_status("simulate " + source_path("problems/paper-gains-replay.json") +
                    " --integrator rk4 --step 1e-3 >/dev/null 2>&1"),
            3);
  EXPECT_EQ(run_status("simulate " + source_path("problems/aerospace2023.json") +
                    " --cert /nonexistent.json >/dev/null 2>&1"),
            2);
}
#endif

}  // namespace
}  // namespace helisynth
