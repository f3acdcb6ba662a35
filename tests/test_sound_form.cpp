// The sound form of LMI (31) (MODEL.md 4b) and the decay rate (issue 17 item 2): delta against a
// dense sampling of sigma_max(H(Omega) - I), the 12-block LMI against the quadratic form of V3'
// along error system (7) with the true f1(x1) = I + Delta, the affine builder against the direct
// block assembly, the verifier's rejections of tampered sound certificates, version-1
// certificates, the replay's attitude box, and V3(t) <= V3(0) exp(-2 alpha t) along a replay.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "helisynth/certificate.hpp"
#include "helisynth/closed_loop.hpp"
#include "helisynth/envelope.hpp"
#include "helisynth/error.hpp"
#include "helisynth/frontier.hpp"
#include "helisynth/lipschitz.hpp"
#include "helisynth/lmi.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/solve.hpp"
#include "helisynth/synthesise.hpp"
#include "helisynth/verify.hpp"
#include "support/reference_forms.hpp"
#include "support/cli.hpp"

namespace helisynth {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using nlohmann::json;

double sigma_max(const Eigen::Matrix3d& A) { return Eigen::JacobiSVD<Eigen::Matrix3d>(A).singularValues()(0); }

// sigma_max(H(Omega) - I) sampled on a grid of the box (psi does not enter H). The maximum of
// a continuous function over the box is at least every sampled value.
double sampled_delta(double phi_max, double theta_max, int grid) {
  double best = 0.0;
  for (int i = 0; i <= grid; ++i)
    for (int j = 0; j <= grid; ++j) {
      const double phi = -phi_max + 2.0 * phi_max * i / grid;
      const double theta = -theta_max + 2.0 * theta_max * j / grid;
      best = std::max(best, sigma_max(kinematics_deviation(phi, theta)));
    }
  return best;
}

TEST(SoundDelta, NeverBelowTheSampledNormAndCloseForSmallBoxes) {
  // H - I written independently of kinematics_deviation, from eq. (1)'s H(Omega).
  const double phi = 0.3, theta = -0.2;
  Eigen::Matrix3d H;
  H << 1, std::sin(phi) * std::tan(theta), std::cos(phi) * std::tan(theta),  //
      0, std::cos(phi), -std::sin(phi),                                        //
      0, std::sin(phi) / std::cos(theta), std::cos(phi) / std::cos(theta);
  EXPECT_LT((kinematics_deviation(phi, theta) - (H - Eigen::Matrix3d::Identity())).cwiseAbs().maxCoeff(), 1e-15);

  double worst_small = 0.0;
  for (double a : {0.02, 0.05, 0.1, 0.2, 0.3, 0.6, 0.9, 1.2}) {
    for (double b : {0.02, 0.05, 0.1, 0.2, 0.3, 0.6, 0.9, 1.2}) {
      const double sampled = sampled_delta(a, b, 60);
      const AttitudeBound bound = attitude_delta(Eigen::Vector2d(a, b));
      EXPECT_GE(bound.delta, sampled) << "box " << a << ", " << b;
      EXPECT_GE(bound.delta, bound.delta_nominal);
      const double ratio = bound.delta / sampled;
      if (a <= 0.3 && b <= 0.3) worst_small = std::max(worst_small, ratio);
      if (a == b && a <= 0.1) {
        EXPECT_LT(ratio, 1.02) << "square box " << a;
      }
      std::printf("  delta(%.2f, %.2f) = %.6f, sampled %.6f, ratio %.4f\n", a, b, bound.delta, sampled, ratio);
    }
  }
  // Issue 14: at most about 1.15 for boxes up to 0.3 rad (U ignores the entries' signs).
  EXPECT_LT(worst_small, 1.16);
  // MODEL.md 4b's worked example: delta = 0.1430098 for the box (0.1, 0.1).
  EXPECT_NEAR(attitude_delta(Eigen::Vector2d(0.1, 0.1)).delta, 0.1430098, 5e-7);
}

TEST(SoundDelta, RejectsBoxesOutsideTheAttitudeDomain) {
  EXPECT_THROW(attitude_delta(Eigen::Vector2d(0.1, 1.5707963267948966)), InputError);
  EXPECT_THROW(attitude_delta(Eigen::Vector2d(0.0, 0.1)), InputError);
  EXPECT_THROW(attitude_delta(Eigen::Vector2d(std::nan(""), 0.1)), InputError);
}

json paper_airframe() { return {{"mass", 8}, {"gravity", 9.81}, {"inertia", {0.26, 0.35, 0.29}}}; }

json bundled(const std::string& name) {
  std::ifstream in(std::string(HELISYNTH_SOURCE_DIR) + "/problems/" + name);
  return json::parse(in);
}

// MODEL.md 4b's worked example (CVXOPT and CSDP agree on t* = -0.670445).
json worked_example() {
  const json free = {{"min", 0.01}, {"max", 1000}};
  return {{"name", "model-4b-worked-example"},
          {"airframe", paper_airframe()},
          {"lmi",
           {{"lipschitz", {{"rates", {0.2, 0.2, 0.2}}, {"attitude", {0.1, 0.1}}}},
            {"epsilon", {1, 1, free, free, free, free, free, free}}}}};
}

TEST(SoundForm, ProblemFileDefaultsAndErrors) {
  const Problem p = problem_from_json(worked_example());
  EXPECT_EQ(p.lmi.form, LmiForm::Sound);
  EXPECT_NEAR(p.lmi.M2, 0.00951926, 5e-8);
  EXPECT_NEAR(p.lmi.delta, 0.1430098, 5e-7);
  EXPECT_EQ(epsilon_count(p.lmi), 8);
  EXPECT_TRUE(p.lmi.epsilon[7].free);

  json paper = worked_example();
  paper["lmi"]["lipschitz"].erase("attitude");
  paper["lmi"]["epsilon"] = {{"min", 0.01}, {"max", 1000}};
  const Problem q = problem_from_json(paper);
  EXPECT_EQ(q.lmi.form, LmiForm::Paper);
  EXPECT_TRUE(q.lmi.epsilon[5].free);
  EXPECT_FALSE(q.lmi.epsilon[6].free);  // one {min, max} frees only the form's multipliers

  const auto error_at = [](const json& doc) {
    try {
      problem_from_json(doc);
    } catch (const InputError& e) {
      return e.path() + ": " + e.reason();
    }
    return std::string("accepted");
  };
  json six = worked_example();
  six["lmi"]["epsilon"] = {1, 1, 1, 1, 1, 1};
  EXPECT_NE(error_at(six).find("/lmi/epsilon: expected 8 entries for the sound form"), std::string::npos) << error_at(six);
  json printed = worked_example();
  printed["lmi"]["layout"] = "as-printed";
  EXPECT_NE(error_at(printed).find("/lmi/layout: the sound form is defined in the corrected layout"), std::string::npos);
  json no_attitude = worked_example();
  no_attitude["lmi"]["lipschitz"].erase("attitude");
  no_attitude["lmi"]["form"] = "sound";
  EXPECT_NE(error_at(no_attitude).find("/lmi/lipschitz: the sound form needs an attitude box"), std::string::npos);
  json paper_with_box = worked_example();
  paper_with_box["lmi"]["form"] = "paper";
  paper_with_box["lmi"]["epsilon"] = {1, 1, 1, 1, 1, 1};
  EXPECT_NE(error_at(paper_with_box).find("/lmi/lipschitz/attitude: the paper form"), std::string::npos);
  json typed = {{"airframe", paper_airframe()}, {"lmi", {{"M1", 0}, {"M2", 0.01}, {"form", "sound"}}}};
  EXPECT_NE(error_at(typed).find("missing required key \"delta\""), std::string::npos) << error_at(typed);
  typed["lmi"]["delta"] = -1;
  EXPECT_NE(error_at(typed).find("/lmi/delta"), std::string::npos) << error_at(typed);
  json big = worked_example();
  big["lmi"]["lipschitz"]["attitude"] = {0.1, 1.6};
  EXPECT_NE(error_at(big).find("/lmi/lipschitz/attitude/1"), std::string::npos) << error_at(big);
}

std::mt19937& rng() {
  static std::mt19937 g(20261218);
  return g;
}

MatrixXd random_matrix(int n) {
  std::normal_distribution<double> N(0.0, 1.0);
  MatrixXd A(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) A(i, j) = N(rng());
  return A;
}

// A point where every coefficient of every variable matters (nothing zero, nothing symmetric
// by accident), for the comparison of the two routes.
Decision random_decision(const LmiParams& p) {
  const int n = p.channels;
  Decision d;
  const MatrixXd A = random_matrix(n), B = random_matrix(n);
  d.P1 = A * A.transpose() + MatrixXd::Identity(n, n);
  d.P3 = B * B.transpose() + MatrixXd::Identity(n, n);
  d.P2 = random_matrix(n);
  d.X = random_matrix(n);
  d.Y = random_matrix(n);
  d.gamma = 0.37;
  std::uniform_real_distribution<double> U(0.1, 3.0);
  for (int i = 0; i < kMaxEpsilon; ++i) d.epsilon[static_cast<std::size_t>(i)] = p.epsilon[static_cast<std::size_t>(i)].free ? U(rng()) : p.epsilon[static_cast<std::size_t>(i)].value;
  return d;
}

TEST(SoundForm, AffineBuilderEqualsBlockAssemblyWithDecayRate) {
  for (LmiForm form : {LmiForm::Paper, LmiForm::Sound}) {
    for (double alpha : {0.0, 0.7}) {
      LmiParams p;
      p.channels = 3;
      p.form = form;
      p.M1 = 0.11;
      p.M2 = 0.23;
      p.delta = 0.31;
      p.decay_rate = alpha;
      p.epsilon[2].free = true;
      p.epsilon[2].min = 0.1;
      p.epsilon[2].max = 10;
      p.epsilon[6] = EpsilonSpec{true, 1.0, 0.1, 10};
      p.epsilon[7].value = 2.5;
      const Lmi lmi = build_lmi(p);
      const Decision d = random_decision(p);
      const VectorXd x = pack(lmi, d);
      const MatrixXd affine = lmi.blocks[0].evaluate(x);
      const MatrixXd direct = assemble_M(d, p);
      const int size = (form == LmiForm::Sound ? 12 : 10) * 3;
      ASSERT_EQ(affine.rows(), size);
      ASSERT_EQ(direct.rows(), size);
      EXPECT_LT((affine - direct).cwiseAbs().maxCoeff(), 1e-12) << to_string(form) << ", alpha " << alpha;
      // The decay terms by hand: block (1,2) of M is P1 - Y + 2 alpha P2.
      const MatrixXd b12 = direct.block(0, 3, 3, 3);
      EXPECT_LT((b12 - (d.P1 - d.Y + 2 * alpha * d.P2)).cwiseAbs().maxCoeff(), 1e-12);
      if (form == LmiForm::Sound) {
        EXPECT_LT((direct.block(0, 30, 3, 3) - d.P1).cwiseAbs().maxCoeff(), 0.0 + 1e-15);            // (1,11)
        EXPECT_LT((direct.block(3, 33, 3, 3) - d.P2.transpose()).cwiseAbs().maxCoeff(), 1e-15);     // (2,12)
        EXPECT_DOUBLE_EQ(direct(30, 30), -d.epsilon[6]);
        EXPECT_DOUBLE_EQ(direct(33, 33), -d.epsilon[7]);
      }
    }
  }
}

// f2 of eq. (5): (0, -J^-1 (w x J w)).
Eigen::Vector4d f2(const Eigen::Vector3d& J, const Eigen::Vector4d& x2) {
  const Eigen::Vector3d w = x2.tail<3>();
  Eigen::Vector4d out;
  out << 0.0, -(w.cross(J.cwiseProduct(w))).cwiseQuotient(J);
  return out;
}

// Theorem 1's derivative bound, checked on error system (7) with the true f1(x1) = I + Delta:
// with L1 = P1^-1 X, L2 = P3^-1 Y^T from a point where the sound LMI holds, every x1til, x2til,
// every attitude in the box and x2, x2hat in the rate box give
//   V3' + 2 alpha V3 <= -gamma |xtil|^2 - (1/eps1 + 1/eps2) |x2til|^2,
// V3 = xtil^T P xtil, V3' = 2 xtil^T P (x1til', x2til'), x1til' = f1(x1) x2til - L1 x1til,
// x2til' = f2(x2) - f2(x2hat) - L2 x1til. Here V3' is computed from (7) directly, not from M.
void expect_derivative_bound(double alpha) {
  json doc = worked_example();
  doc["lmi"]["decay_rate"] = alpha;
  const Problem problem = problem_from_json(doc);
  const Lmi lmi = build_lmi(problem.lmi);
  const SolveResult r = solve_lmi(lmi, Objective::Feasibility);
  ASSERT_EQ(r.status, SolveStatus::Feasible) << "alpha " << alpha << ": " << r.info.message;
  const Decision d = unpack(lmi, r.x);
  const Gains g = extract_gains(d);
  MatrixXd P(8, 8);
  P << d.P1, d.P2, d.P2.transpose(), d.P3;
  const Eigen::Vector3d J(0.26, 0.35, 0.29);
  const Eigen::Vector3d rates = *problem.lmi.rate_box;
  const Eigen::Vector2d box = *problem.lmi.attitude_box;
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::normal_distribution<double> N(0.0, 1.0);
  double worst = -1e300;
  for (int k = 0; k < 20000; ++k) {
    Eigen::Vector4d x2 = Eigen::Vector4d::Zero(), x2hat = Eigen::Vector4d::Zero();
    for (int i = 0; i < 3; ++i) {
      x2(1 + i) = rates(i) * U(rng());
      x2hat(1 + i) = rates(i) * U(rng());
    }
    x2(0) = N(rng());
    x2hat(0) = N(rng());
    // Sample the box's corners often: that is where |Delta| is largest.
    const double phi = k % 4 == 0 ? box(0) : box(0) * U(rng());
    const double theta = k % 4 == 1 ? -box(1) : box(1) * U(rng());
    Eigen::Matrix4d f1 = Eigen::Matrix4d::Identity();
    f1.bottomRightCorner<3, 3>() += kinematics_deviation(phi, theta);
    Eigen::Vector4d x1til;
    for (int i = 0; i < 4; ++i) x1til(i) = N(rng()) * (k % 3 == 0 ? 0.01 : 1.0);
    const Eigen::Vector4d x2til = x2 - x2hat;
    const Eigen::Vector4d x1dot = f1 * x2til - g.L1 * x1til;
    const Eigen::Vector4d x2dot = f2(J, x2) - f2(J, x2hat) - g.L2 * x1til;
    VectorXd xt(8), xdot(8);
    xt << x1til, x2til;
    xdot << x1dot, x2dot;
    const double V3 = xt.dot(P * xt);
    const double V3dot = 2.0 * xt.dot(P * xdot);
    const double bound = -d.gamma * xt.squaredNorm() - (1.0 / d.epsilon[0] + 1.0 / d.epsilon[1]) * x2til.squaredNorm();
    worst = std::max(worst, (V3dot + 2 * alpha * V3 - bound) / xt.squaredNorm());
  }
  EXPECT_LE(worst, 1e-9) << "alpha " << alpha;
}

TEST(SoundForm, LmiImpliesTheDerivativeBoundWithTheTrueKinematics) {
  expect_derivative_bound(0.0);
  expect_derivative_bound(0.02);  // the worked example certifies alpha up to about 0.0286
}

Verdict verify_json(const json& cert) {
  VerifyOptions o;
  o.replay = false;
  return verify_certificate(cert, o);
}

std::string failed_checks(const Verdict& v) {
  std::string s;
  for (const Check& c : v.checks)
    if (!c.passed) s += c.name + " ";
  return s;
}

const Check* find_check(const Verdict& v, const std::string& name) {
  for (const Check& c : v.checks)
    if (c.name == name) return &c;
  return nullptr;
}

json sound_certificate() {
  static const json cert = [] {
    const Synthesis s = synthesise(problem_from_json(worked_example()));
    return to_json(s.certificate);
  }();
  return cert;
}

TEST(SoundVerify, HonestCertificateIsValidAndSaysWhatItProves) {
  const json cert = sound_certificate();
  EXPECT_EQ(cert["format_version"], 2);
  EXPECT_EQ(cert["lmi_data"]["form"], "sound");
  EXPECT_EQ(cert["variables"]["epsilon"].size(), 8u);
  EXPECT_NEAR(cert["t"].get<double>(), -0.670445, 1e-5);
  const Verdict v = verify_json(cert);
  EXPECT_TRUE(v.valid) << failed_checks(v);
  const Check* claim = find_check(v, "claim");
  ASSERT_NE(claim, nullptr);
  EXPECT_NE(claim->detail.find("x1 stays in the attitude box"), std::string::npos) << claim->detail;
  EXPECT_EQ(find_check(v, "lmi-M")->detail.find("of (31)"), std::string::npos);
}

TEST(SoundVerify, LoweredDeltaRejected) {
  json cert = sound_certificate();
  cert["lmi_data"]["delta"] = cert["lmi_data"]["delta"].get<double>() * 0.5;
  const Verdict v = verify_json(cert);
  EXPECT_FALSE(v.valid);
  EXPECT_NE(failed_checks(v).find("lmi-data"), std::string::npos) << failed_checks(v);
}

TEST(SoundVerify, EnlargedAttitudeBoxRejectedEvenWithTheDigestRecomputed) {
  json cert = sound_certificate();
  cert["problem"]["lmi"]["lipschitz"]["attitude"] = {0.2, 0.2};
  cert["problem_sha256"] = problem_digest(cert["problem"]);
  const Verdict v = verify_json(cert);
  EXPECT_FALSE(v.valid);
  EXPECT_NE(failed_checks(v).find("form"), std::string::npos) << failed_checks(v);  // recorded box differs
  // Enlarging the recorded box too: the LMI data (delta) is then smaller than the box gives.
  cert["lmi_data"]["attitude"] = {0.2, 0.2};
  const Verdict w = verify_json(cert);
  EXPECT_FALSE(w.valid);
  EXPECT_NE(failed_checks(w).find("lmi-data"), std::string::npos) << failed_checks(w);
}

TEST(SoundVerify, FormLabelMustAgreeWithTheProblem) {
  json cert = sound_certificate();
  cert["lmi_data"]["form"] = "paper";
  cert["lmi_data"]["delta"] = nullptr;
  const Verdict v = verify_json(cert);
  EXPECT_FALSE(v.valid);
  EXPECT_NE(failed_checks(v).find("form"), std::string::npos) << failed_checks(v);
  // Consistently relabelled (problem and data): checked as the paper form, whose 10-block LMI
  // the recorded blocks and multipliers do not match.
  json relabelled = sound_certificate();
  relabelled["problem"]["lmi"]["form"] = "paper";
  relabelled["problem"]["lmi"]["lipschitz"].erase("attitude");
  json six = relabelled["problem"]["lmi"]["epsilon"];
  six.erase(6);
  six.erase(6);
  relabelled["problem"]["lmi"]["epsilon"] = six;
  relabelled["problem_sha256"] = problem_digest(relabelled["problem"]);
  relabelled["lmi_data"]["form"] = "paper";
  relabelled["lmi_data"]["delta"] = nullptr;
  relabelled["lmi_data"]["attitude"] = nullptr;
  const Verdict w = verify_json(relabelled);
  EXPECT_FALSE(w.valid);
  EXPECT_NE(failed_checks(w).find("epsilon"), std::string::npos) << failed_checks(w);
  const Check* claim = find_check(w, "claim");
  if (claim != nullptr) {
    EXPECT_EQ(claim->detail.find("sound"), std::string::npos);
  }
}

// A version-1 certificate is what this tool wrote before the sound form: format_version 1,
// lmi_data without form, delta and attitude, a replay without max_attitude_ratio.
TEST(SoundVerify, VersionOneCertificateReadAsThePaperForm) {
  json doc = worked_example();
  doc["lmi"]["lipschitz"].erase("attitude");
  doc["lmi"]["epsilon"] = {1, 1, {{"min", 0.01}, {"max", 1000}}, {{"min", 0.01}, {"max", 1000}},
                           {{"min", 0.01}, {"max", 1000}}, {{"min", 0.01}, {"max", 1000}}};
  json cert = to_json(synthesise(problem_from_json(doc)).certificate);
  ASSERT_EQ(cert["lmi_data"]["form"], "paper");
  cert["format_version"] = 1;
  for (const char* key : {"form", "delta", "attitude"}) cert["lmi_data"].erase(key);
  const Verdict v = verify_json(cert);
  EXPECT_TRUE(v.valid) << failed_checks(v);
  EXPECT_NE(find_check(v, "form")->detail.find("format version 1"), std::string::npos);
  EXPECT_NE(find_check(v, "claim")->detail.find("not proven where roll or pitch is non-zero"), std::string::npos);
  // A version-1 file carrying version-2 fields is malformed.
  cert["lmi_data"]["form"] = "paper";
  EXPECT_THROW(verify_json(cert), InputError);
}

// lmi.decay_rate alpha >= 1/2 is never certifiable: M's Schur complement over block (3,3)
// (X^T against -eps5 I) has (1,1) block -sym(X) + X^T X / eps5 + 2 alpha P1 + (terms >= 0), and
// -sym(X) + X^T X / eps5 = (X - eps5 I)^T (X - eps5 I) / eps5 - eps5 I >= -eps5 I, while
// (30) asks P1 > eps5 I; so it is >= (2 alpha - 1) eps5 I >= 0 and M < 0 fails. The solver must
// find t* > 0 even without any nonlinearity (M1 = M2 = 0) and with every free eps it allows.
TEST(DecayRate, HalfOrMoreIsInfeasibleForAnyData) {
  for (double alpha : {0.5, 1.0}) {
    LmiParams p;
    p.channels = 1;
    p.M1 = p.M2 = 0.0;
    p.decay_rate = alpha;
    for (auto& e : p.epsilon) e = EpsilonSpec{true, 1.0, 1e-4, 1e4};
    const SolveResult r = solve_lmi(build_lmi(p), Objective::Feasibility);
    EXPECT_EQ(r.status, SolveStatus::Infeasible) << "alpha " << alpha << ": t* = " << r.t;
  }
  LmiParams p;
  p.channels = 1;
  p.decay_rate = 0.1;
  for (auto& e : p.epsilon) e = EpsilonSpec{true, 1.0, 1e-4, 1e4};
  EXPECT_EQ(solve_lmi(build_lmi(p), Objective::Feasibility).status, SolveStatus::Feasible);
}

// Along the replay of a sound-form certificate with decay rate alpha, while the run stays in
// the certified domain, V3' <= -2 alpha V3 (the LMI's other terms are <= 0), so
// V3(t) <= V3(0) exp(-2 alpha t) with the certificate's P at every sample. The near-hover
// problem certifies alpha up to about 0.0286 (frontier --scale lmi.decay_rate).
TEST(DecayRate, ReplayedObserverErrorDecaysAtTheCertifiedRate) {
  for (double alpha : {0.0, 0.01, 0.025}) {
    Problem problem = load_problem_file(std::string(HELISYNTH_SOURCE_DIR) + "/problems/near-hover.json");
    json doc = problem.document;
    doc["lmi"]["decay_rate"] = alpha;
    problem = problem_from_json(doc);
    const Synthesis s = synthesise(problem);
    ASSERT_EQ(s.certificate.status, SolveStatus::Feasible) << "alpha " << alpha;
    ASSERT_TRUE(s.certificate.replay && s.certificate.replay->constraints_held) << "alpha " << alpha;
    const Decision& d = s.certificate.decision;
    MatrixXd P(8, 8);
    P << d.P1, d.P2, d.P2.transpose(), d.P3;
    const ClosedLoopSpec spec =
        make_closed_loop_spec(problem, s.certificate.gains.L1, s.certificate.gains.L2, d.epsilon[0], d.epsilon[1]);
    double V0 = -1.0, worst = 0.0;
    long samples = 0;
    simulate(spec, SimulationSettings{}, [&](const Sample& x) {
      VectorXd e(8);
      e << x.x1 - x.x1hat, x.x2 - x.x2hat;
      const double V = e.dot(P * e);
      if (V0 < 0) V0 = V;
      worst = std::max(worst, V / (V0 * std::exp(-2 * alpha * x.t)));
      ++samples;
    });
    EXPECT_GT(samples, 1000);
    EXPECT_GT(V0, 0.0);
    // The integration is error-controlled at rtol 1e-8: allow that, nothing more.
    EXPECT_LE(worst, 1.0 + 1e-6) << "alpha " << alpha;
  }
}

// tests/data/reference_forms.json: t* of the sound and paper forms (and decay rates) by CVXOPT,
// with CSDP as a second route (scripts/reference_lmi.py forms), written from MODEL.md alone.
using test_support::is_polytopic;
using test_support::reference_forms;

TEST(SoundReference, TStarOfEveryCaseReducedAndFull) {
  SolverSettings full;
  full.reduce = false;
  int checked = 0;
  const json forms = reference_forms();
  for (const json& c : forms.at("cases")) {
    if (is_polytopic(c.at("problem"))) continue;  // tests/test_polytopic.cpp
    const Problem problem = problem_from_json(c.at("problem"));
    const Lmi lmi = build_lmi(problem.lmi);
    const double expected = c.at("t_star").get<double>();
    for (const SolverSettings& settings : {SolverSettings{}, full}) {
      const SolveResult r = solve_lmi(lmi, Objective::Feasibility, settings);
      EXPECT_NE(r.status, SolveStatus::Inaccurate) << c.at("name");
      EXPECT_EQ(r.status == SolveStatus::Feasible, expected < 0) << c.at("name");
      EXPECT_NEAR(r.t, expected, 1e-6) << c.at("name") << (settings.reduce ? " (reduced)" : " (full)");
    }
    ++checked;
  }
  EXPECT_GE(checked, 24);
}

// The certified envelope's ends against the reference's bisections (feasible lower end and
// infeasible upper end of each bracket), through largest_scale as synth's hint uses it.
TEST(SoundReference, LargestScaleBracketsTheReferenceFrontiers) {
  ScaleSearchSettings settings;
  settings.tol = 1e-6;
  int checked = 0;
  const json forms = reference_forms();
  for (const json& f : forms.at("frontiers")) {
    if (f.at("rate_bound") != "norm") continue;  // polytopic: tests/test_polytopic.cpp
    json doc = {{"airframe", paper_airframe()}, {"lmi", {{"epsilon", f.at("eps")}, {"form", f.at("form")}}}};
    std::string key;
    double base = 0.0;
    if (f.at("scale") == "attitude") {
      base = 0.1;
      doc["lmi"]["lipschitz"] = {{"rates", f.at("rates")}, {"attitude", {base, base}}};
      key = "lmi.lipschitz.attitude";
    } else {
      base = 1.0;
      doc["lmi"]["lipschitz"] = {{"rates", {base, base, base}}};
      if (f.at("attitude").is_array()) doc["lmi"]["lipschitz"]["attitude"] = f.at("attitude");
      key = "lmi.lipschitz.rates";
    }
    const LargestScale s = largest_scale(doc, key, 0.01, 1.0, settings);
    if (!f.at("certifiable").get<bool>()) {
      EXPECT_FALSE(s.found) << f.dump();
    } else {
      ASSERT_TRUE(s.found) << f.dump();
      // The tool's data are rounded up, so its frontier may sit a hair inside the exact one.
      EXPECT_GE(s.scale_lo * base, f.at("scale_lo").get<double>() - 2e-6) << f.dump();
      EXPECT_LE(s.scale_lo * base, f.at("scale_hi").get<double>()) << f.dump();
    }
    ++checked;
  }
  EXPECT_EQ(checked, 4);
}

// near-hover.json's replay peaks at |phi| = 0.0369 rad (max_attitude_ratio 0.369 of 0.1). With
// the phi bound at 0.03 the LMI is easier (delta shrinks) and the replay leaves the box: a
// domain failure located on phi, with the measured value and the bound in its reason.
TEST(SoundReplay, LeavingTheAttitudeBoxIsADomainFailureOnItsChannel) {
  json doc = bundled("near-hover.json");
  const Synthesis inside = synthesise(problem_from_json(doc));
  ASSERT_TRUE(inside.certificate.replay);
  ASSERT_TRUE(inside.certificate.replay->max_attitude_ratio);
  const double peak_phi = (*inside.certificate.replay->max_attitude_ratio)(0) * 0.1;
  EXPECT_GT(peak_phi, 0.03);
  doc["lmi"]["lipschitz"]["attitude"] = {0.03, 0.1};
  const Synthesis s = synthesise(problem_from_json(doc));
  ASSERT_EQ(s.certificate.status, SolveStatus::Feasible);
  ASSERT_TRUE(s.certificate.replay);
  const SimulationSummary& r = *s.certificate.replay;
  EXPECT_FALSE(r.constraints_held);
  ASSERT_TRUE(r.failure);
  EXPECT_EQ(r.failure->kind, FailureKind::Domain);
  EXPECT_EQ(r.failure->channel, "phi");
  EXPECT_EQ(r.failure->reason.rfind("left the certified domain: |phi| = ", 0), 0u) << r.failure->reason;
  EXPECT_NE(r.failure->reason.find(" > 0.03"), std::string::npos) << r.failure->reason;
  EXPECT_GT(r.failure->time, 0.0);
  // The run stopped at the crossing: its attitude ratio on phi is 1 there (to the locator's accuracy).
  EXPECT_NEAR((*r.max_attitude_ratio)(0), 1.0, 1e-6);
}

// frontier --scale lmi.lipschitz.attitude on the sound form, default bracket [1/16, 16]: scales
// that take the box to pi/2 or beyond count as not feasible. certified.json's rate box with a
// base attitude box of 0.1 rad: the reference frontier is 0.0403629 to 0.0403637 rad.
TEST(SoundFrontier, AttitudeScaleBracketsTheReference) {
  json doc = bundled("certified.json");
  const json free = {{"min", 0.01}, {"max", 1000}};
  doc["lmi"]["lipschitz"]["attitude"] = {0.1, 0.1};
  doc["lmi"]["epsilon"] = {1, 1, free, free, free, free, free, free};
  FrontierSettings settings;
  settings.lo = 0.05;
  settings.tol = 1e-5;
  const FrontierResult r = find_frontier(doc, {"lmi.lipschitz.attitude"}, settings);
  EXPECT_GE(r.scale_lo * 0.1, 0.0403629 * (1 - 2e-5));
  EXPECT_LE(r.scale_lo * 0.1, 0.0403637);
  EXPECT_GE(r.scale_hi * 0.1, 0.0403629);
  EXPECT_TRUE(r.monotone);
}

// ---------------------------------------------------------------------------------------------
// Through the binary: synth's exit 4 and its recovery hint, envelope.

using test::run_status;

std::string temp(const std::string& name) { return ::testing::TempDir() + "/test_sound_form_" + name; }

using test::slurp;

void write(const std::string& file, const json& doc) { std::ofstream(file) << doc.dump(2); }


// certified.json's replay peaks at |r| = 0.300 rad/s (its description): with the rate box
// halved (0.25 on r) the LMI only gets easier (M2 shrinks) and the replay leaves the box.
TEST(SynthCli, FeasibleLmiWithAFailedReplayExitsFourAndKeepsTheCertificate) {
  json doc = bundled("certified.json");
  doc["lmi"]["lipschitz"]["rates"] = {0.175, 0.15, 0.25};
  const std::string problem = temp("halved.json"), cert = temp("halved.cert.json"), out = temp("halved.out"),
                    log = temp("halved.log");
  write(problem, doc);
  std::remove(cert.c_str());
  EXPECT_EQ(run_status("synth " + problem + " -o " + cert + " --json > " + out + " 2> " + log), 4);
  const json summary = json::parse(slurp(out));
  EXPECT_EQ(summary.at("status"), "feasible");
  EXPECT_LT(summary.at("t").get<double>(), 0.0);
  ASSERT_TRUE(summary.at("replay").is_object());
  EXPECT_EQ(summary.at("replay").at("constraints_held"), false);
  EXPECT_EQ(summary.at("replay").at("failure").at("kind"), "domain");
  const std::string text = slurp(log);
  EXPECT_NE(text.find("left the certified domain"), std::string::npos) << text;
  EXPECT_NE(text.find("exit 4"), std::string::npos) << text;
  EXPECT_EQ(text.find("stayed in the"), std::string::npos) << text;
  // The certificate is written for inspection, and verify rejects it.
  EXPECT_EQ(json::parse(slurp(cert)).at("status"), "feasible");
  EXPECT_EQ(run_status("verify " + cert + " -q"), 1);
  // -q: silent, same exit code.
  EXPECT_EQ(run_status("synth " + problem + " -o " + cert + " -q 2> " + log), 4);
  EXPECT_EQ(slurp(log), "");
}

// The attitude hint against the reference frontier (reference_forms.json: the largest uniform
// attitude box for certified.json's rates is in [0.0403629, 0.0403637] rad).
TEST(SynthCli, InfeasibleDomainProblemGetsTheLargestBoxesOfItsShape) {
  json doc = bundled("certified.json");
  const json free = {{"min", 0.01}, {"max", 1000}};
  doc["lmi"]["lipschitz"]["attitude"] = {0.1, 0.1};
  doc["lmi"]["epsilon"] = {1, 1, free, free, free, free, free, free};
  const std::string problem = temp("hint.json"), cert = temp("hint.cert.json"), out = temp("hint.out"),
                    log = temp("hint.log");
  write(problem, doc);
  EXPECT_EQ(run_status("synth " + problem + " -o " + cert + " --json > " + out + " 2> " + log), 1);
  const json hint = json::parse(slurp(out)).at("hint");
  const double attitude = hint.at("attitude").at("values").at(0).get<double>();
  EXPECT_GE(attitude, 0.0403629 * (1 - 1e-3));  // bisection to 1e-3 relative
  EXPECT_LE(attitude, 0.0403637);
  const double rates = hint.at("rates").at("scale").get<double>();
  EXPECT_GT(rates, 0.0);
  EXPECT_LT(rates, 1.0);
  EXPECT_LT(hint.at("rates").at("t").get<double>(), 0.0);
  const std::string text = slurp(log);
  EXPECT_NE(text.find("hint: the largest certifiable attitude box of this shape (rate box fixed)"), std::string::npos) << text;
  EXPECT_NE(text.find("hint: the largest certifiable rate box of this shape (attitude box fixed)"), std::string::npos) << text;
  // With eps at most 100 no attitude box is certifiable (reference: t* = 0.1449 at 0.001 rad).
  const json tight = {{"min", 0.01}, {"max", 100}};
  doc["lmi"]["epsilon"] = {1, 1, tight, tight, tight, tight, tight, tight};
  write(problem, doc);
  EXPECT_EQ(run_status("synth " + problem + " -o " + cert + " --json > " + out + " 2> " + log), 1);
  EXPECT_TRUE(json::parse(slurp(out)).at("hint").at("attitude").at("scale").is_null());
  EXPECT_NE(slurp(log).find("hint: no attitude box of this shape is certifiable"), std::string::npos);
}

// near-hover.json's attitude box is 0.1 rad; the reference's largest uniform rate box with that
// attitude box is in [0.2564739, 0.2564748] rad/s, i.e. rate scale 1.28237 of 0.2 rad/s. Just
// inside it the largest attitude scale is above 1, just outside below 1.
TEST(EnvelopeCli, CrossesTheReferenceRateFrontierAtTheProblemsAttitudeBox) {
  const std::string out = temp("envelope.jsonl");
  ASSERT_EQ(run_status("envelope " + std::string(HELISYNTH_SOURCE_DIR) + "/problems/near-hover.json --rates 1.28:1.285:2 --tol 1e-4 -q -o " + out), 0);
  std::istringstream lines(slurp(out));
  std::vector<json> records;
  for (std::string line; std::getline(lines, line);) records.push_back(json::parse(line));
  ASSERT_EQ(records.size(), 2u);
  EXPECT_EQ(records[0].at("rates_scale"), 1.28);
  EXPECT_GT(records[0].at("attitude_scale_lo").get<double>(), 1.0);
  EXPECT_LT(records[1].at("attitude_scale_hi").get<double>(), 1.0);
  EXPECT_NEAR(records[1].at("rates").at(0).get<double>(), 0.257, 1e-12);
  // Far outside the rate frontier of any attitude box: null attitude fields.
  ASSERT_EQ(run_status("envelope " + std::string(HELISYNTH_SOURCE_DIR) + "/problems/near-hover.json --rates 3:3:1 -q -o " + out), 0);
  const json far = json::parse(slurp(out));
  EXPECT_TRUE(far.at("attitude").is_null());
  EXPECT_TRUE(far.at("attitude_scale_lo").is_null());
  // A paper-form problem has no attitude box to trade: exit 2.
  EXPECT_EQ(run_status("envelope " + std::string(HELISYNTH_SOURCE_DIR) + "/problems/certified.json -q 2> " + temp("env.err")), 2);
  EXPECT_NE(slurp(temp("env.err")).find("the envelope needs the sound form"), std::string::npos);
}

}  // namespace
}  // namespace helisynth
