// The barrier solver on LMIs with known answers, and its derivatives by finite differences.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include <sys/resource.h>
#include <unistd.h>

#include <Eigen/Eigenvalues>

#include "solver/barrier.hpp"
#include "solver/ipopt/ipopt_clock.hpp"
#include "solver/newton_engine.hpp"
#include "solver/reduce.hpp"
#include "helisynth/solve.hpp"
#include "helisynth/verify.hpp"
#include "support/lmi_fixtures.hpp"

using namespace helisynth;

namespace {

// An Lmi made by hand: blocks only, one variable layout entry per scalar.
Lmi hand_lmi(int nvars) {
  Lmi lmi;
  lmi.variables.count = nvars;
  lmi.variables.gamma = 0;  // unused by Feasibility mode
  lmi.params.radius = 1e9;
  return lmi;
}

AffineBlock block(const std::string& name, const Eigen::MatrixXd& F0, const std::vector<Eigen::MatrixXd>& Fi,
                  bool relaxed = true) {
  AffineBlock b;
  b.name = name;
  b.size = static_cast<int>(F0.rows());
  b.relaxed = relaxed;
  b.F0 = F0;
  for (const auto& F : Fi) {
    std::vector<SymEntry> e;
    for (int r = 0; r < F.rows(); ++r)
      for (int c = 0; c < F.cols(); ++c)
        if (F(r, c) != 0.0) e.push_back({r, c, F(r, c)});
    b.F.push_back(e);
  }
  return b;
}

double lambda_max(const Eigen::MatrixXd& A) {
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(A).eigenvalues().maxCoeff();
}

LmiParams helicopter(double M1, double M2, bool free_eps) {
  LmiParams p;
  p.M1 = M1;
  p.M2 = M2;
  for (auto& e : p.epsilon) {
    e.free = free_eps;
    e.value = 1.0;
    e.min = 0.01;
    e.max = 1000.0;
  }
  return p;
}

// Independent acceptance of a feasible result: eigenvalues of every block from scratch, and
// the gains against their definitions.
void expect_certified_feasible(const Lmi& lmi, const SolveResult& r) {
  ASSERT_EQ(r.status, SolveStatus::Feasible) << r.info.message;
  const Decision d = unpack(lmi, r.x);
  EXPECT_LT(lambda_max(assemble_M(d, lmi.params)), 0.0);
  const int n = lmi.variables.n;
  Eigen::MatrixXd P(2 * n, 2 * n);
  P << d.P1, d.P2, d.P2.transpose(), d.P3;
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(P).eigenvalues().minCoeff(), 0.0);
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(d.P1 - d.epsilon[4] * I).eigenvalues().minCoeff(), 0.0);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(d.P3 - d.epsilon[5] * I).eigenvalues().minCoeff(), 0.0);
  EXPECT_GT(d.gamma, 0.0);
  for (std::size_t i = 0; i < 6; ++i) {
    const EpsilonSpec& e = lmi.params.epsilon[i];
    if (e.free) {
      EXPECT_GE(d.epsilon[i], e.min);
      EXPECT_LE(d.epsilon[i], e.max);
    }
  }
  const Gains g = extract_gains(d);
  EXPECT_LT((d.P1 * g.L1 - d.X).norm(), 1e-9 * d.X.norm());
  EXPECT_LT((d.P3 * g.L2 - d.Y.transpose()).norm(), 1e-9 * d.Y.norm());
}

}  // namespace

// minimise t s.t. diag(x - 1, -x) <= t I: t* = max(x - 1, -x) minimised at x = 1/2, t* = -1/2.
TEST(SolveKnown, ClosedFormNegativeTStar) {
  Lmi lmi = hand_lmi(1);
  Eigen::Matrix2d F0, F1;
  F0 << -1, 0, 0, 0;
  F1 << 1, 0, 0, -1;
  lmi.blocks.push_back(block("D", F0, {F1}));
  SolveResult r = solve_lmi(lmi, Objective::Feasibility);
  EXPECT_EQ(r.status, SolveStatus::Feasible);
  EXPECT_NEAR(r.t, -0.5, 1e-7);
  EXPECT_NEAR(r.x[0], 0.5, 1e-6);
  EXPECT_LE(r.t_lower, -0.5 + 1e-12);
}

// [[x, 1], [1, -x]] has eigenvalues +-sqrt(1 + x^2): t* = 1 at x = 0, and the dual optimum is
// Z = [[1, 1], [1, 1]] / 2 (tr Z = 1, <Z, F_x> = 0, <Z, F0> = 1 = t*).
TEST(SolveKnown, ClosedFormInfeasibleWithKnownDual) {
  Lmi lmi = hand_lmi(1);
  Eigen::Matrix2d F0, F1;
  F0 << 0, 1, 1, 0;
  F1 << 1, 0, 0, -1;
  lmi.blocks.push_back(block("E", F0, {F1}));
  SolveResult r = solve_lmi(lmi, Objective::Feasibility);
  EXPECT_EQ(r.status, SolveStatus::Infeasible);
  EXPECT_NEAR(r.t, 1.0, 1e-7);
  EXPECT_NEAR(r.x[0], 0.0, 1e-6);
  ASSERT_EQ(r.dual.size(), 1u);
  Eigen::Matrix2d Zs;
  Zs << 0.5, 0.5, 0.5, 0.5;
  EXPECT_LT((r.dual[0].Z - Zs).cwiseAbs().maxCoeff(), 1e-6);
}

// Lyapunov: A^T P + P A < 0, P > I has a solution iff A is Hurwitz.
TEST(SolveKnown, LyapunovFeasibleIffHurwitz) {
  auto lyapunov = [](const Eigen::Matrix2d& A) {
    Lmi lmi = hand_lmi(3);  // P = [[x0, x1], [x1, x2]]
    lmi.params.radius = 1e3;
    std::vector<Eigen::MatrixXd> E(3, Eigen::MatrixXd::Zero(2, 2));
    E[0](0, 0) = 1;
    E[1](0, 1) = E[1](1, 0) = 1;
    E[2](1, 1) = 1;
    std::vector<Eigen::MatrixXd> Flyap, Fneg;
    for (const auto& Ei : E) {
      Flyap.push_back(A.transpose() * Ei + Ei * A);
      Fneg.push_back(-Ei);
    }
    lmi.blocks.push_back(block("lyap", Eigen::MatrixXd::Zero(2, 2), Flyap));
    lmi.blocks.push_back(block("P>I", Eigen::MatrixXd::Identity(2, 2), Fneg));
    return std::make_pair(lmi, solve_lmi(lmi, Objective::Feasibility));
  };
  Eigen::Matrix2d stable, unstable;
  stable << -1, 2, 0, -3;
  unstable << 0.1, 1, -1, 0.1;  // eigenvalues 0.1 +- i
  auto [ls, rs] = lyapunov(stable);
  EXPECT_EQ(rs.status, SolveStatus::Feasible);
  EXPECT_LT(lambda_max(ls.blocks[0].evaluate(rs.x)), 0.0);
  EXPECT_LT(lambda_max(ls.blocks[1].evaluate(rs.x)), 0.0);
  auto [lu, ru] = lyapunov(unstable);
  EXPECT_EQ(ru.status, SolveStatus::Infeasible);
  EXPECT_GT(ru.t_lower, 0.0);
}

// The paper's printed instance with all eps = 1 is infeasible. The (2,2) Schur complement
// gives a closed-form lower bound: for n = 1,
//   2 p2 + p2^2/eps5 + p3^2/eps4 + (eps3 + eps4) M2 + 1/eps1 + 1/eps2 + gamma
//   >= -1 + 0.6 + 2 + p3^2 > 0,
// so no point exists and t* > 0.
TEST(SolveHelicopter, PrintedInstanceIsInfeasible) {
  LmiParams p = helicopter(0.2, 0.3, false);
  for (int n : {1, 4}) {
    p.channels = n;
    Lmi lmi = build_lmi(p);
    SolveResult r = solve_lmi(lmi, Objective::Feasibility);
    EXPECT_EQ(r.status, SolveStatus::Infeasible) << "n = " << n;
    EXPECT_GT(r.t_lower, 0.0);
    EXPECT_EQ(r.dual.size(), lmi.blocks.size());
    // Dual feasibility of the returned point: sum_k tr Z_k = 1 over the relaxed blocks.
    double tr = 0.0;
    for (std::size_t k = 0; k < lmi.blocks.size(); ++k)
      if (lmi.blocks[k].relaxed) tr += r.dual[k].Z.trace();
    EXPECT_NEAR(tr, 1.0, 1e-6);
  }
}

// The LMI is invariant under V -> Q^T V Q (Q orthogonal) of every variable, since
// M(Q^T V Q) = (I_10 (x) Q)^T M(V) (I_10 (x) Q); by convexity an optimum can be averaged over Q
// into multiples of I, i.e. the n = 1 problem. So t* does not depend on n.
TEST(SolveHelicopter, TStarIndependentOfChannelCount) {
  LmiParams p = helicopter(0.2, 0.3, false);
  p.channels = 1;
  const double t1 = solve_lmi(build_lmi(p), Objective::Feasibility).t;
  p.channels = 3;
  SolverSettings full;  // the full 30 x 30 system, not its n = 1 reduction
  full.reduce = false;
  const double t3 = solve_lmi(build_lmi(p), Objective::Feasibility, full).t;
  EXPECT_NEAR(t1, t3, 1e-7);
}

TEST(SolveHelicopter, FeasibleVariantIsCertifiedForEveryObjective) {
  LmiParams p = helicopter(0.01, 0.01, true);
  Lmi lmi = build_lmi(p);
  SolveResult feas = solve_lmi(lmi, Objective::Feasibility);
  expect_certified_feasible(lmi, feas);
  EXPECT_LT(feas.t, 0.0);
  SolveResult decay = solve_lmi(lmi, Objective::MaxDecay);
  expect_certified_feasible(lmi, decay);
  EXPECT_GT(decay.gamma, unpack(lmi, feas.x).gamma);
  EXPECT_LE(lambda_max(assemble_M(unpack(lmi, decay.x), p)), -p.margin * (1 - 1e-9));
  SolveResult centre = solve_lmi(lmi, Objective::AnalyticCenter);
  expect_certified_feasible(lmi, centre);
  EXPECT_LE(lambda_max(assemble_M(unpack(lmi, centre.x), p)), -p.margin);
}

// The gradient and Hessian of `f` at z (evaluated there) against central differences of its
// value and gradient (step 1e-6).
void expect_derivatives_match_differences(detail::BarrierFunction& f, const Eigen::VectorXd& z) {
  ASSERT_TRUE(f.evaluate(z.data()));
  const Eigen::VectorXd g = f.gradient();
  const Eigen::MatrixXd H = f.hessian();
  const double h = 1e-6;
  for (int i = 0; i < z.size(); ++i) {
    Eigen::VectorXd zp = z, zm = z;
    zp[i] += h;
    zm[i] -= h;
    ASSERT_TRUE(f.evaluate(zp.data()));
    const double fp = f.value();
    const Eigen::VectorXd gp = f.gradient();
    ASSERT_TRUE(f.evaluate(zm.data()));
    const double fm = f.value();
    const Eigen::VectorXd gm = f.gradient();
    EXPECT_NEAR(g[i], (fp - fm) / (2 * h), 1e-6 * std::max(1.0, std::abs(g[i]))) << "gradient " << i;
    const Eigen::VectorXd col = (gp - gm) / (2 * h);
    for (int j = 0; j < z.size(); ++j)
      EXPECT_NEAR(H(j, i), col[j], 1e-5 * std::max(1.0, std::abs(H(j, i)))) << "hessian " << j << "," << i;
  }
}

// Gradient and Hessian of the centring objective against central differences.
TEST(Barrier, DerivativesMatchFiniteDifferences) {
  LmiParams p = helicopter(0.2, 0.3, true);
  p.channels = 2;
  Lmi lmi = build_lmi(p);
  for (auto mode : {detail::BarrierMode::Feasibility, detail::BarrierMode::MaxDecay}) {
    // A well-interior point: moderate variables, free eps mid-range, t (or -margin) one above
    // the largest eigenvalue of the relaxed blocks.
    Decision d;
    d.P1 = 3.0 * Eigen::MatrixXd::Identity(2, 2);
    d.P3 = 2.0 * Eigen::MatrixXd::Identity(2, 2);
    d.P2 = (Eigen::MatrixXd(2, 2) << 0.1, -0.2, 0.3, 0.05).finished();
    d.X = (Eigen::MatrixXd(2, 2) << 0.4, 0.1, -0.3, 0.2).finished();
    d.Y = (Eigen::MatrixXd(2, 2) << 0.2, -0.1, 0.5, 0.3).finished();
    d.gamma = 0.5;
    d.epsilon = {1.0, 2.0, 0.5, 3.0, 1.5, 0.8};
    Eigen::VectorXd z = pack(lmi, d);
    double top = -1e300;
    for (const auto& b : lmi.blocks)
      if (b.relaxed) top = std::max(top, lambda_max(b.evaluate(z)));
    double margin = 0.0;
    if (mode == detail::BarrierMode::Feasibility) {
      z.conservativeResize(z.size() + 1);
      z[z.size() - 1] = top + 1.0;
    } else {
      margin = -(top + 1.0);
    }
    detail::BarrierFunction f(lmi, mode, 0.3, margin, 100.0);
    ASSERT_TRUE(f.evaluate(z.data()));
    expect_derivatives_match_differences(f, z);
  }
}

// The weighted barrier of the n = 1 reduction (block weights n, norm weights n on the
// matrix variables) against central differences, at a small radius where the radius term
// matters, and against the full n = 3 barrier at the lifted point: same value up to the
// dropped constant 2 log R, and gradients related by the lift (src/reduce.hpp).
TEST(Barrier, WeightedReductionDerivativesMatchFiniteDifferences) {
  LmiParams p = helicopter(0.2, 0.3, true);
  p.channels = 3;
  p.radius = 40.0;
  const Lmi full = build_lmi(p);
  const Lmi red = detail::reduce_lmi(full);
  Decision d;
  d.P1 = Eigen::MatrixXd::Constant(1, 1, 3.0);
  d.P3 = Eigen::MatrixXd::Constant(1, 1, 2.0);
  d.P2 = Eigen::MatrixXd::Constant(1, 1, 0.1);
  d.X = Eigen::MatrixXd::Constant(1, 1, 0.4);
  d.Y = Eigen::MatrixXd::Constant(1, 1, 0.2);
  d.gamma = 0.5;
  d.epsilon = {1.0, 1.0, 0.5, 3.0, 1.5, 0.8};
  Eigen::VectorXd x1 = pack(red, d);
  double top = -1e300;
  for (const auto& b : red.blocks)
    if (b.relaxed) top = std::max(top, lambda_max(b.evaluate(x1)));
  Eigen::VectorXd z(x1.size() + 1);
  z << x1, top + 1.0;
  detail::BarrierFunction f(red, detail::BarrierMode::Feasibility, 0.3, 0.0, p.radius);
  ASSERT_TRUE(f.evaluate(z.data()));
  const Eigen::VectorXd g = f.gradient();
  const double f0 = f.value();
  expect_derivatives_match_differences(f, z);
  // The full barrier at the lifted point: phi_full = phi_reduced (the constant 2 log R is
  // dropped in both), and d phi_full / d V[a,a] = d phi_reduced / d v / n.
  Eigen::VectorXd zf(full.variables.count + 1);
  zf << detail::lift_primal(full, red, x1), z[z.size() - 1];
  detail::BarrierFunction ff(full, detail::BarrierMode::Feasibility, 0.3, 0.0, p.radius);
  ASSERT_TRUE(ff.evaluate(zf.data()));
  EXPECT_NEAR(ff.value(), f0, 1e-12 * std::abs(f0));
  const Eigen::VectorXd gf = ff.gradient();
  EXPECT_NEAR(gf[full.variables.X], g[red.variables.X] / 3.0, 1e-12);           // X[0,0]
  EXPECT_NEAR(gf[full.variables.X + 4], g[red.variables.X] / 3.0, 1e-12);       // X[1,1]
  EXPECT_NEAR(gf[full.variables.gamma], g[red.variables.gamma], 1e-12);
  EXPECT_NEAR(gf[gf.size() - 1], g[g.size() - 1], 1e-12);                  // t
}

TEST(Barrier, OutsideTheDomainIsAnEvaluationError) {
  Lmi lmi = build_lmi(helicopter(0.2, 0.3, false));
  detail::BarrierFunction f(lmi, detail::BarrierMode::Feasibility, 1.0, 0.0, 1e9);
  Eigen::VectorXd z = Eigen::VectorXd::Zero(lmi.variables.count + 1);
  z[z.size() - 1] = -10.0;  // t far below lambda_max of the constant blocks
  EXPECT_FALSE(f.evaluate(z.data()));
}

// A centring from a point that is already centred returns it untouched without calling
// Ipopt (Ipopt's own iteration-0 test would stop there too: |grad|_inf <= tol); the clock
// counter shows that no Ipopt call ran. From an off-centre point Ipopt runs.
TEST(NewtonEngine, CentredStartReturnsWithoutCallingIpopt) {
  const Lmi lmi = build_lmi(helicopter(0.2, 0.3, false));
  detail::BarrierFunction f(lmi, detail::BarrierMode::Feasibility, 1.0, 0.0, 1e9);
  Eigen::VectorXd z = Eigen::VectorXd::Zero(lmi.variables.count + 1);
  z[z.size() - 1] = 100.0;
  ASSERT_TRUE(f.evaluate(z.data()));
  detail::NewtonEngine engine(NewtonEngineSettings{});
  detail::NewtonLimits tight;
  tight.tol = 1e-9;
  const long long before = detail::ipopt_clock_reads();
  const detail::NewtonOutcome first = engine.minimise(f, z, tight);
  ASSERT_TRUE(first.converged()) << first.message;
  EXPECT_GT(first.iterations, 0);
  const long long after_first = detail::ipopt_clock_reads();
  EXPECT_GT(after_first, before);
  ASSERT_TRUE(f.evaluate(first.z.data()));
  ASSERT_LE(f.gradient().lpNorm<Eigen::Infinity>(), tight.tol);
  const detail::NewtonOutcome again = engine.minimise(f, first.z, tight);
  EXPECT_TRUE(again.converged());
  EXPECT_EQ(again.iterations, 0);
  EXPECT_EQ(again.z, first.z);
  EXPECT_EQ(detail::ipopt_clock_reads(), after_first);  // Ipopt was not called
}

// For M2 >= 1/4 no eps makes (31) feasible (derivation in scripts/reference_lmi.py: the
// Schur blocks give (eps5 - y)^2 < (eps5 - y^2/eps6)(eps5 - 2 eps6 sqrt(M2)), impossible when
// sqrt(M2) >= 1/2). Numerically: with every eps free over six decades, t* stays positive and
// shrinks with the lower eps bound, while M2 = 0.01 is feasible in the same box.
TEST(SolveHelicopter, NoEpsilonRescuesM2OfAQuarterOrMore) {
  for (double M2 : {0.25, 0.3, 1.0}) {
    LmiParams p = helicopter(1e-3, M2, true);
    p.channels = 1;
    for (auto& e : p.epsilon) {
      e.min = 1e-3;
      e.max = 1e3;
    }
    const SolveResult r = solve_lmi(build_lmi(p), Objective::Feasibility);
    EXPECT_EQ(r.status, SolveStatus::Infeasible) << "M2 = " << M2 << ": t = " << r.t;
    EXPECT_GT(r.t_lower, 0.0) << "M2 = " << M2;
  }
  LmiParams p = helicopter(1e-3, 0.01, true);
  p.channels = 1;
  EXPECT_EQ(solve_lmi(build_lmi(p), Objective::Feasibility).status, SolveStatus::Feasible);
}

// Ipopt's Initialize() reads ./ipopt.opt: a file in the current folder must not change the
// solve. The hostile file caps Ipopt at one iteration with a loose tolerance and asks for a
// linear solver this build lacks; any of those would change the result or fail the solve.
TEST(SolveIsolation, OptionFileInCurrentFolderIsIgnored) {
  namespace fs = std::filesystem;
  const Lmi lmi = build_lmi(helicopter(0.2, 0.3, false));
  const SolveResult clean = solve_lmi(lmi, Objective::Feasibility);
  const fs::path home = fs::current_path();
  const fs::path dir = fs::temp_directory_path() / ("helisynth-ipopt-opt-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  {
    std::ofstream opt(dir / "ipopt.opt");
    opt << "max_iter 1\ntol 0.5\nacceptable_tol 0.5\nlinear_solver ma57\nprint_level 12\n";
  }
  fs::current_path(dir);
  const SolveResult hostile = solve_lmi(lmi, Objective::Feasibility);
  fs::current_path(home);
  fs::remove_all(dir);
  EXPECT_EQ(hostile.status, clean.status) << hostile.info.message;
  EXPECT_EQ(hostile.t, clean.t);  // bit-identical: same options, same iterates
  EXPECT_EQ(hostile.info.newton_iterations, clean.info.newton_iterations);
  EXPECT_EQ(hostile.x, clean.x);
}

// Ipopt's task timers read the cheap clock inside a solve (src/ipopt_backend.cpp): the
// interposed getrusage must be the one libipopt calls (a build that stopped exporting it
// would read 0 here), the iterates must be bit-identical with the real system call, and
// outside a solve getrusage must be the kernel's (the cheap clock reports ru_maxrss 0; a
// running process has a resident set).
TEST(IpoptClock, SolveReadsTheCheapClockAndIteratesDoNotDependOnIt) {
  const Lmi lmi = build_lmi(helicopter(0.2, 0.3, true));
  const long long before = detail::ipopt_clock_reads();
  const SolveResult cheap = solve_lmi(lmi, Objective::Feasibility);
  const long long reads = detail::ipopt_clock_reads() - before;
  EXPECT_GE(reads, cheap.info.newton_iterations) << "libipopt's getrusage calls do not reach the interposed one";
  detail::set_ipopt_cheap_clock(false);
  const SolveResult real = solve_lmi(lmi, Objective::Feasibility);
  detail::set_ipopt_cheap_clock(true);
  EXPECT_EQ(detail::ipopt_clock_reads() - before, reads);  // none while switched off
  EXPECT_EQ(real.status, cheap.status);
  EXPECT_EQ(real.t, cheap.t);
  EXPECT_EQ(real.info.newton_iterations, cheap.info.newton_iterations);
  EXPECT_EQ(real.x, cheap.x);
  struct rusage usage {};
  ASSERT_EQ(getrusage(RUSAGE_SELF, &usage), 0);
  EXPECT_GT(usage.ru_maxrss, 0);
  EXPECT_EQ(detail::ipopt_clock_reads() - before, reads);
}

// feasp's radius at the ends of the double range: R^2 over- or underflows, the solve must not.
// R = 1e308 is inactive (t* as at R = 1e9, the reference radius), but the dual's residuals sit
// at the rounding floor, so it proves infeasibility only within about 1e15: not "infeasible"
// but inaccurate, with the radius reached in the message (issue 19 item 4). At R = 1e-300, x is 0 up
// to rounding, so t* is the largest eigenvalue of the constant terms F_k0 of the relaxed
// blocks (computed here by Eigen), and the dual point must prove infeasibility within R; with
// free eps the lower bounds 0.01 cannot hold inside the ball at all.
TEST(SolveRadius, ExtremeRadiiAreDecided) {
  for (bool free_eps : {false, true}) {
    LmiParams p = helicopter(0.2, 0.3, free_eps);
    const double t_ref = solve_lmi(build_lmi(p), Objective::Feasibility).t;
    p.radius = 1e308;
    const SolveResult big = solve_lmi(build_lmi(p), Objective::Feasibility);
    EXPECT_EQ(big.status, SolveStatus::Inaccurate) << big.info.message;
    EXPECT_EQ(big.info.reason, SolveReason::NumericalFailure);
    EXPECT_NE(big.info.message.find("short of lmi.radius 1.000e+308: undecided"), std::string::npos)
        << big.info.message;
    EXPECT_TRUE(big.dual.empty());
    EXPECT_NEAR(big.t, t_ref, 1e-6);

    p.radius = 1e-300;
    const Lmi lmi = build_lmi(p);
    const SolveResult tiny = solve_lmi(lmi, Objective::Feasibility);
    ASSERT_EQ(tiny.status, SolveStatus::Infeasible) << tiny.info.message;
    EXPECT_EQ(tiny.info.reason, SolveReason::Decided);
    if (!free_eps) {
      double t0 = -std::numeric_limits<double>::infinity();
      for (const auto& b : lmi.blocks)
        if (b.relaxed) t0 = std::max(t0, lambda_max(b.F0));
      EXPECT_NEAR(tiny.t, t0, 1e-6);
    }
    std::vector<Eigen::MatrixXd> Z;
    for (const auto& d : tiny.dual) Z.push_back(d.Z);
    const DualProof proof = prove_infeasible(lmi, Z);
    EXPECT_TRUE(proof.proven) << proof.detail;
    EXPECT_GE(proof.radius, p.radius);
  }
}

// All six eps free with lower bounds m = (3, 4, 0.01, ...): no point of the bounds lies within
// |x|_2 < |m|_2 = sqrt(9 + 16 + 4e-4) ~ 5.00004 (every other variable is unbounded, so the
// box's point nearest the origin is m itself). For a radius between max m_i = 4 and |m|_2 the
// claim "infeasible within R" is true, and the dual must prove it up to |m|_2, not only up
// to max m_i (a dual on one bound alone reaches only that).
TEST(SolveRadius, EmptyBoxDualProvesTheTwoNormRadius) {
  LmiParams p = helicopter(0.2, 0.3, true);
  p.epsilon[0].min = 3.0;
  p.epsilon[1].min = 4.0;
  const double m = std::sqrt(9.0 + 16.0 + 4 * 0.01 * 0.01);
  for (double R : {4.5, 5.0}) {
    p.radius = R;
    const Lmi lmi = build_lmi(p);
    const SolveResult r = solve_lmi(lmi, Objective::Feasibility);
    ASSERT_EQ(r.status, SolveStatus::Infeasible) << r.info.message;
    std::vector<Eigen::MatrixXd> Z;
    for (const auto& d : r.dual) Z.push_back(d.Z);
    const DualProof proof = prove_infeasible(lmi, Z);
    ASSERT_TRUE(proof.proven) << proof.detail;
    EXPECT_GE(proof.radius, R);
    EXPECT_NEAR(proof.radius, m, 1e-12 * m);
  }
}

// t_lower = t - m mu is a bound on t* only at a centre. Starve the centring (few Newton
// iterations, long steps in mu) so that the path stops off its centre with t < 0: the verdict
// (feasible) stands, t still bounds t* from above, and no false dual bound is reported.
TEST(SolveBounds, OffCentreStopReportsNoDualBound) {
  const Lmi lmi = build_lmi(helicopter(0.01, 0.01, true));
  const SolveResult ref = solve_lmi(lmi, Objective::Feasibility);
  ASSERT_EQ(ref.status, SolveStatus::Feasible);
  int off_centre = 0;
  for (int max_newton : {5, 8})
    for (double factor : {0.1, 0.02, 0.005}) {
      SolverSettings s;
      s.newton.max_iterations = max_newton;
      s.mu_factor = factor;
      const SolveResult r = solve_lmi(lmi, Objective::Feasibility, s);
      if (r.status == SolveStatus::Inaccurate) continue;
      EXPECT_EQ(r.status, SolveStatus::Feasible);
      EXPECT_GE(r.t, ref.t_lower);
      EXPECT_LE(r.t_lower, ref.t);
      if (r.t_lower == std::numeric_limits<double>::lowest()) ++off_centre;
    }
  EXPECT_GT(off_centre, 0) << "no setting stopped off the centre: the test no longer tests that case";
}

TEST(SolveReasonNames, EveryReasonHasItsName) {
  EXPECT_STREQ(to_string(SolveReason::Decided), "decided");
  EXPECT_STREQ(to_string(SolveReason::IterationLimit), "iteration-limit");
  EXPECT_STREQ(to_string(SolveReason::GapTooWide), "gap-too-wide");
  EXPECT_STREQ(to_string(SolveReason::NumericalFailure), "numerical-failure");
}

// An iteration limit the user set is reported as such, not as a numerical failure; a solve
// stopped with t* near 0 inside the gap is "gap-too-wide".
TEST(SolveReasonNames, UndecidedSolvesSayWhy) {
  SolverSettings s;
  s.max_outer = 2;
  const SolveResult r = solve_lmi(build_lmi(helicopter(0.2, 0.3, false)), Objective::Feasibility, s);
  EXPECT_EQ(r.status, SolveStatus::Inaccurate);
  EXPECT_EQ(r.info.reason, SolveReason::IterationLimit) << r.info.message;
  // diag(x, -x) <= t I has t* = 0 exactly (x = 0): never decidable by the sign of t.
  Lmi lmi = hand_lmi(1);
  Eigen::Matrix2d F0 = Eigen::Matrix2d::Zero(), F1;
  F1 << 1, 0, 0, -1;
  lmi.blocks.push_back(block("Z", F0, {F1}));
  const SolveResult z = solve_lmi(lmi, Objective::Feasibility);
  EXPECT_EQ(z.status, SolveStatus::Inaccurate);
  EXPECT_EQ(z.info.reason, SolveReason::GapTooWide) << z.info.message;
}

// Warm starts (a sweep's neighbour): the verdict and t* are the cold start's, the dual still
// proves infeasibility, and an unusable start is rejected rather than trusted.
TEST(SolveWarmStart, SameAnswerAsTheColdStart) {
  LmiParams p = helicopter(0.01, 0.01, false);
  test::free_epsilons(p, 0.01, 1000.0, 2, 6);
  const SolveResult neighbour = solve_lmi(build_lmi(p), Objective::Feasibility);
  ASSERT_EQ(neighbour.status, SolveStatus::Feasible);
  for (double M2 : {0.011, 0.05, 0.3}) {  // 0.3 >= 1/4: infeasible for every eps
    p.M2 = M2;
    const Lmi lmi = build_lmi(p);
    const SolveResult cold = solve_lmi(lmi, Objective::Feasibility);
    for (double mu : {1e-2, 1e-4}) {
      const SolveResult warm = solve_lmi(lmi, Objective::Feasibility, {}, WarmStart{neighbour.x, mu});
      EXPECT_EQ(warm.status, cold.status) << "M2 = " << M2 << ", mu = " << mu << ": " << warm.info.message;
      EXPECT_NEAR(warm.t, cold.t, 1e-7) << "M2 = " << M2 << ", mu = " << mu;
      if (warm.status == SolveStatus::Infeasible) {
        std::vector<Eigen::MatrixXd> Z;
        for (const auto& d : warm.dual) Z.push_back(d.Z);
        const DualProof proof = prove_infeasible(lmi, Z);
        EXPECT_TRUE(proof.proven) << proof.detail;
        EXPECT_GE(proof.radius, lmi.params.radius);
      }
    }
  }
  p.M2 = 0.0105;  // a close neighbour: the path from the warm start goes through
  EXPECT_TRUE(solve_lmi(build_lmi(p), Objective::Feasibility, {}, WarmStart{neighbour.x, 1e-3}).info.warm_started);
  const Lmi lmi = build_lmi(p);
  const SolveResult wrong_size = solve_lmi(lmi, Objective::Feasibility, {}, WarmStart{Eigen::VectorXd::Zero(3), 1e-3});
  EXPECT_FALSE(wrong_size.info.warm_started);
  Eigen::VectorXd outside = neighbour.x;
  outside[lmi.variables.eps[2]] = 2000.0;  // above eps3's max
  const SolveResult rejected = solve_lmi(lmi, Objective::Feasibility, {}, WarmStart{outside, 1e-3});
  EXPECT_FALSE(rejected.info.warm_started);
  EXPECT_EQ(rejected.status, solve_lmi(lmi, Objective::Feasibility).status);
}

// A warm path that stalls is abandoned at once for the cold start. On this pair (the README's
// worked example, M1 = 0.0025, from M2 = 0 to 0.0075 with every eps free) the warm path's
// centring stalls at mu = 1e-5; retreating with ever shorter mu steps used to cost 218 Newton
// iterations against 36 cold. Same t* as cold, and the waste is bounded.
TEST(SolveWarmStart, StalledWarmPathFallsBackToColdAtOnce) {
  LmiParams p = helicopter(0.0025, 0.0, true);
  const SolveResult anchor = solve_lmi(build_lmi(p), Objective::Feasibility);
  ASSERT_EQ(anchor.status, SolveStatus::Feasible);
  p.M2 = 0.0075;
  const Lmi lmi = build_lmi(p);
  const SolveResult cold = solve_lmi(lmi, Objective::Feasibility);
  const SolveResult warm = solve_lmi(lmi, Objective::Feasibility, {}, WarmStart{anchor.x, 1e-3});
  EXPECT_EQ(warm.status, cold.status) << warm.info.message;
  EXPECT_NEAR(warm.t, cold.t, 1e-7);
  EXPECT_FALSE(warm.info.warm_started);  // abandoned for the cold start
  EXPECT_LE(warm.info.newton_iterations, cold.info.newton_iterations + 60);
}

// A radius small enough that the usual start point, pulled inside it, breaks the free eps'
// lower bounds (four eps >= 0.01 need |x| >= 0.02): the solve starts inside the bound box
// instead and decides; the dual point proves infeasibility within R (rigorous check).
TEST(SolveRadius, SmallRadiusWithFreeEpsIsDecided) {
  LmiParams p = helicopter(0.01, 0.01, false);
  test::free_epsilons(p, 0.01, 1000.0, 2, 6);
  for (double R : {0.03, 0.025}) {
    p.radius = R;
    const Lmi lmi = build_lmi(p);
    const SolveResult r = solve_lmi(lmi, Objective::Feasibility);
    ASSERT_EQ(r.status, SolveStatus::Infeasible) << "R = " << R << ": " << r.info.message;
    std::vector<Eigen::MatrixXd> Z;
    for (const auto& d : r.dual) Z.push_back(d.Z);
    const DualProof proof = prove_infeasible(lmi, Z);
    EXPECT_TRUE(proof.proven) << proof.detail;
    EXPECT_GE(proof.radius, R);
  }
}

// A hard bound x >= 2 with radius 1: feasp's program is empty, so the answer is infeasible
// with Z = 1 on the bound (c0 = 2, residual -1: no x with |x|_inf < 2 is feasible).
TEST(SolveRadius, HardBoundOutsideTheRadiusIsInfeasible) {
  Lmi lmi = hand_lmi(1);
  lmi.params.radius = 1.0;
  lmi.blocks.push_back(block("x>=2", Eigen::MatrixXd::Constant(1, 1, 2.0), {Eigen::MatrixXd::Constant(1, 1, -1.0)},
                             false));
  lmi.blocks.push_back(block("D", Eigen::MatrixXd::Constant(1, 1, -1.0), {Eigen::MatrixXd::Constant(1, 1, 1.0)}));
  const SolveResult r = solve_lmi(lmi, Objective::Feasibility);
  ASSERT_EQ(r.status, SolveStatus::Infeasible) << r.info.message;
  std::vector<Eigen::MatrixXd> Z;
  for (const auto& d : r.dual) Z.push_back(d.Z);
  const DualProof proof = prove_infeasible(lmi, Z);
  EXPECT_TRUE(proof.proven) << proof.detail;
  EXPECT_NEAR(proof.radius, 2.0, 1e-12);
}
