// The polytopic (mean-value) rate bound of MODEL.md 4c (issue 15): the problem file's
// lmi.rate_bound and null eps3/eps4, the 64 vertex matrices against f2 (every F = f2(x2) -
// f2(x2hat) is D x2til for a D in the convex hull of the vertices, weights solved for), the
// affine builder against the direct block assembly and a hand-written block, t* against
// tests/data/reference_forms.json (CVXOPT / CSDP), and the verifier on honest and tampered
// polytopic certificates.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "helisynth/certificate.hpp"
#include "helisynth/envelope.hpp"
#include "helisynth/error.hpp"
#include "helisynth/lmi.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/solve.hpp"
#include "helisynth/synthesise.hpp"
#include "helisynth/verify.hpp"
#include "support/reference_forms.hpp"

namespace helisynth {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using nlohmann::json;

std::mt19937& rng() {
  static std::mt19937 g(20261218);
  return g;
}

json paper_airframe() { return {{"mass", 8}, {"gravity", 9.81}, {"inertia", {0.26, 0.35, 0.29}}}; }

json free_eps() { return {{"min", 0.01}, {"max", 1000}}; }

// tests/data/reference_forms.json's polytopic_paper_feasible / _infeasible problems.
json paper_polytopic(double rate) {
  return {{"name", "polytopic-test"},
          {"airframe", paper_airframe()},
          {"lmi",
           {{"lipschitz", {{"rates", {rate, rate, rate}}}},
            {"form", "paper"},
            {"rate_bound", "polytopic"},
            {"epsilon", {1, 1, nullptr, nullptr, free_eps(), free_eps()}}}}};
}

std::string error_of(const json& doc) {
  try {
    (void)problem_from_json(doc);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(PolytopicProblem, FieldDefaultsAndErrors) {
  const Problem p = problem_from_json(paper_polytopic(0.3));
  EXPECT_EQ(p.lmi.rate_bound, RateBound::Polytopic);
  EXPECT_FALSE(epsilon_used(p.lmi, 2));
  EXPECT_FALSE(epsilon_used(p.lmi, 3));
  EXPECT_TRUE(epsilon_used(p.lmi, 4));
  EXPECT_EQ(epsilon_count(p.lmi), 6);
  // a1 = (0.35 - 0.29) / 0.26 etc. (MODEL.md 4a), by hand.
  EXPECT_NEAR(p.lmi.rate_coefficients(0), 0.06 / 0.26, 1e-15);
  EXPECT_NEAR(p.lmi.rate_coefficients(1), 0.03 / 0.35, 1e-15);
  EXPECT_NEAR(p.lmi.rate_coefficients(2), -0.09 / 0.29, 1e-15);

  // Default epsilon, and one {min, max} for every used entry: eps3, eps4 stay out of x.
  json doc = paper_polytopic(0.3);
  doc["lmi"].erase("epsilon");
  EXPECT_EQ(make_layout(problem_from_json(doc).lmi).count, 2 * 10 + 3 * 16 + 1);  // no free eps
  doc["lmi"]["epsilon"] = free_eps();
  const LmiParams all_free = problem_from_json(doc).lmi;
  const VariableLayout L = make_layout(all_free);
  EXPECT_EQ(L.eps[2], -1);
  EXPECT_EQ(L.eps[3], -1);
  EXPECT_GE(L.eps[4], 0);
  EXPECT_EQ(L.count, 2 * 10 + 3 * 16 + 1 + 4);  // eps1, eps2, eps5, eps6

  // A number or a range at entry 3 or 4: an error naming the form.
  doc = paper_polytopic(0.3);
  doc["lmi"]["epsilon"][2] = 1;
  std::string e = error_of(doc);
  EXPECT_NE(e.find("/lmi/epsilon/2"), std::string::npos) << e;
  EXPECT_NE(e.find("paper form with the polytopic rate bound"), std::string::npos) << e;
  doc["lmi"]["epsilon"][2] = nullptr;
  doc["lmi"]["epsilon"][3] = free_eps();
  e = error_of(doc);
  EXPECT_NE(e.find("/lmi/epsilon/3"), std::string::npos) << e;
  // null where the form uses the multiplier, and null with the norm bound.
  doc = paper_polytopic(0.3);
  doc["lmi"]["epsilon"][4] = nullptr;
  EXPECT_NE(error_of(doc).find("/lmi/epsilon/4"), std::string::npos) << error_of(doc);
  doc = paper_polytopic(0.3);
  doc["lmi"]["rate_bound"] = "norm";
  EXPECT_NE(error_of(doc).find("/lmi/epsilon/2"), std::string::npos) << error_of(doc);
  // The sound form takes 8 entries with 3, 4 null.
  doc = paper_polytopic(0.2);
  doc["lmi"]["form"] = "sound";
  doc["lmi"]["lipschitz"]["attitude"] = {0.1, 0.1};
  EXPECT_NE(error_of(doc).find("8 entries for the sound form with the polytopic rate bound"), std::string::npos)
      << error_of(doc);
  doc["lmi"]["epsilon"] = {1, 1, nullptr, nullptr, 1, 1, 1, 1};
  EXPECT_EQ(error_of(doc), "");
  // Needs lmi.lipschitz.rates, the corrected layout; a bad name is named.
  doc = paper_polytopic(0.3);
  doc["lmi"].erase("lipschitz");
  doc["lmi"]["M1"] = 0;
  doc["lmi"]["M2"] = 0.1;
  EXPECT_NE(error_of(doc).find("/lmi/rate_bound"), std::string::npos) << error_of(doc);
  doc = paper_polytopic(0.3);
  doc["lmi"]["layout"] = "as-printed";
  EXPECT_NE(error_of(doc).find("/lmi/layout"), std::string::npos) << error_of(doc);
  doc = paper_polytopic(0.3);
  doc["lmi"]["rate_bound"] = "box";
  EXPECT_NE(error_of(doc).find("/lmi/rate_bound"), std::string::npos) << error_of(doc);
}

// f2 of eq. (5): (0, -J^-1 (w x J w)), written from the equation, not from rate_vertices.
Eigen::Vector4d f2(const Eigen::Vector3d& J, const Eigen::Vector4d& x2) {
  const Eigen::Vector3d w = x2.tail<3>();
  Eigen::Vector4d out;
  out << 0.0, -(w.cross(J.cwiseProduct(w))).cwiseQuotient(J);
  return out;
}

TEST(PolytopicVertices, SixtyFourNamedVerticesCoverEveryMeanValueMatrix) {
  const Eigen::Vector3d box(0.35, 0.3, 0.5);
  json doc = paper_polytopic(1.0);
  doc["lmi"]["lipschitz"]["rates"] = {box(0), box(1), box(2)};
  const LmiParams p = problem_from_json(doc).lmi;
  const std::vector<RateVertex> vs = rate_vertices(p);
  ASSERT_EQ(vs.size(), 64u);
  std::set<std::string> names;
  for (const RateVertex& v : vs) names.insert(v.name);
  EXPECT_EQ(names.size(), 64u);
  EXPECT_EQ(vs.front().name, "M[++++++]");
  EXPECT_EQ(vs[1].name, "M[+++++-]");
  EXPECT_EQ(vs.back().name, "M[------]");
  // Vertex M[+-+-+-] by hand: row p (q, r) = (+q, -r), row q (p, r) = (+p, -r), row r (p, q) = (+p, -q).
  const Eigen::Vector3d J(0.26, 0.35, 0.29);
  const double a1 = (J(1) - J(2)) / J(0), a2 = (J(2) - J(0)) / J(1), a3 = (J(0) - J(1)) / J(2);
  Eigen::Matrix4d hand = Eigen::Matrix4d::Zero();
  hand(1, 2) = a1 * -box(2);
  hand(1, 3) = a1 * box(1);
  hand(2, 1) = a2 * -box(2);
  hand(2, 3) = a2 * box(0);
  hand(3, 1) = a3 * -box(1);
  hand(3, 2) = a3 * box(0);
  const RateVertex& v = vs[0b010101];
  EXPECT_EQ(v.name, "M[+-+-+-]");
  EXPECT_LT((v.D - hand).cwiseAbs().maxCoeff(), 1e-16);
  // The data error bound is small and covers at least one rounding of each non-zero entry.
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      EXPECT_EQ(v.D_error(i, j) > 0.0, v.D(i, j) != 0.0);
      EXPECT_LE(v.D_error(i, j), 1e-14);
      EXPECT_GE(v.D_error(i, j), 0x1p-53 * std::fabs(v.D(i, j)));
    }

  // Every pair x2, x2hat in the box: F = f2(x2) - f2(x2hat) = D x2til with row i of D the mean
  // (midpoint) gradient, whose two rates lie in the box; their bilinear weights over the row
  // vertices are non-negative, sum to 1, and the product weights over the 64 named vertices
  // reproduce F.
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::normal_distribution<double> N(0.0, 1.0);
  const int rate_of[6] = {1, 2, 0, 2, 0, 1};  // the signs' rates in row order: (q, r), (p, r), (p, q)
  double worst = 0.0;
  for (int k = 0; k < 2000; ++k) {
    Eigen::Vector4d x2, x2hat;
    x2(0) = N(rng());
    x2hat(0) = N(rng());
    for (int i = 0; i < 3; ++i) {
      x2(1 + i) = box(i) * (k % 7 == 0 ? (U(rng()) < 0 ? -1.0 : 1.0) : U(rng()));
      x2hat(1 + i) = box(i) * U(rng());
    }
    const Eigen::Vector4d F = f2(J, x2) - f2(J, x2hat);
    const Eigen::Vector3d mid = (x2.tail<3>() + x2hat.tail<3>()) / 2.0;
    Eigen::Matrix4d D = Eigen::Matrix4d::Zero();
    double weight_sum = 0.0;
    for (const RateVertex& vert : vs) {
      double lambda = 1.0;
      for (int s = 0; s < 6; ++s) {
        const double sign = vert.name[static_cast<std::size_t>(2 + s)] == '+' ? 1.0 : -1.0;
        const double w = (1.0 + sign * mid(rate_of[s]) / box(rate_of[s])) / 2.0;  // in [0, 1]
        ASSERT_GE(w, 0.0);
        ASSERT_LE(w, 1.0);
        lambda *= w;
      }
      weight_sum += lambda;
      D += lambda * vert.D;
    }
    EXPECT_NEAR(weight_sum, 1.0, 1e-13);
    const Eigen::Vector4d x2til = x2 - x2hat;
    worst = std::max(worst, (D * x2til - F).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-14);
}

Decision random_decision(const LmiParams& p) {
  std::normal_distribution<double> N(0.0, 1.0);
  const int n = p.channels;
  auto rnd = [&] {
    MatrixXd A(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) A(i, j) = N(rng());
    return A;
  };
  Decision d;
  const MatrixXd A = rnd(), B = rnd();
  d.P1 = A * A.transpose() + MatrixXd::Identity(n, n);
  d.P3 = B * B.transpose() + MatrixXd::Identity(n, n);
  d.P2 = rnd();
  d.X = rnd();
  d.Y = rnd();
  d.gamma = 0.37;
  std::uniform_real_distribution<double> U(0.1, 3.0);
  for (std::size_t i = 0; i < static_cast<std::size_t>(kMaxEpsilon); ++i)
    d.epsilon[i] = p.epsilon[i].free ? U(rng()) : p.epsilon[i].value;
  return d;
}

TEST(PolytopicLmi, AffineBuilderEqualsBlockAssemblyAtEveryVertex) {
  for (const char* form : {"paper", "sound"}) {
    for (double alpha : {0.0, 0.3}) {
      json doc = paper_polytopic(0.4);
      doc["lmi"]["form"] = form;
      doc["lmi"]["decay_rate"] = alpha;
      const bool sound = std::string(form) == "sound";
      if (sound) {
        doc["lmi"]["lipschitz"]["attitude"] = {0.1, 0.2};
        doc["lmi"]["epsilon"] = {1, 2, nullptr, nullptr, free_eps(), 1.5, free_eps(), 0.7};
      }
      const LmiParams p = problem_from_json(doc).lmi;
      const Lmi lmi = build_lmi(p);
      const std::vector<RateVertex> vs = rate_vertices(p);
      ASSERT_EQ(lmi.blocks.size(), 64u + 4u + 2u * (sound ? 2u : 2u));  // 64 M, P, P1-eps5, P3-eps6, gamma, bounds
      const Decision d = random_decision(p);
      const VectorXd x = pack(lmi, d);
      const int size = (sound ? 10 : 8) * 4;
      const MatrixXd I = MatrixXd::Identity(4, 4);
      for (std::size_t k = 0; k < 64; ++k) {
        const AffineBlock& b = lmi.blocks[k];
        ASSERT_EQ(b.name, vs[k].name);
        ASSERT_EQ(b.size, size);
        const MatrixXd affine = b.evaluate(x);
        const MatrixXd direct = assemble_M(d, p, &vs[k]);
        EXPECT_LT((affine - direct).cwiseAbs().maxCoeff(), 1e-12) << form << " " << b.name;
        // By hand (MODEL.md 4c): block (1,2) P1 - Y + P2 D + 2 alpha P2; (2,2) sym(P2) + gamma I
        // + sym(P3 D) + 2 alpha P3 (+ (eps7 + eps8) delta^2 I); block 6 of (31) is gone, so
        // (2,7) P2^T sits at block column 6 and (2,9) I at column 7.
        const MatrixXd D = vs[k].D;
        EXPECT_LT((direct.block(0, 4, 4, 4) - (d.P1 - d.Y + d.P2 * D + 2 * alpha * d.P2)).cwiseAbs().maxCoeff(), 1e-12);
        MatrixXd pi22 = d.P2 + d.P2.transpose() + d.gamma * I + d.P3 * D + D.transpose() * d.P3 + 2 * alpha * d.P3;
        if (sound) pi22 += (d.epsilon[6] + d.epsilon[7]) * p.delta * p.delta * I;
        EXPECT_LT((direct.block(4, 4, 4, 4) - pi22).cwiseAbs().maxCoeff(), 1e-12);
        EXPECT_LT((direct.block(4, 20, 4, 4) - d.P2.transpose()).cwiseAbs().maxCoeff(), 1e-15);
        EXPECT_LT((direct.block(4, 24, 4, 4) - I).cwiseAbs().maxCoeff(), 1e-15);
        EXPECT_DOUBLE_EQ(direct(0, 0) + direct(4, 4) * 0.0, -2 * d.X(0, 0) + d.gamma + 2 * alpha * d.P1(0, 0));
      }
    }
  }
}

using test_support::is_polytopic;
using test_support::reference_forms;

TEST(PolytopicReference, TStarOfEveryPolytopicCase) {
  int checked = 0;
  const json forms = reference_forms();
  for (const json& c : forms.at("cases")) {
    if (!is_polytopic(c.at("problem"))) continue;
    const Problem problem = problem_from_json(c.at("problem"));
    const Lmi lmi = build_lmi(problem.lmi);
    const double expected = c.at("t_star").get<double>();
    const SolveResult r = solve_lmi(lmi, Objective::Feasibility);  // reduce asked: solved in full
    EXPECT_FALSE(r.info.reduced) << c.at("name");
    // Known limit: just outside the frontier (0 < t* < 1e-3) the dual must prove infeasibility
    // for |x|_2 <= 1e9 with c0 ~ t*, i.e. residuals below ~1e-13, and the numerical duals reach
    // only ~1e6: the solve is then inaccurate, says so, and t still matches.
    const bool near_outside = expected > 0.0 && expected < 1e-3;
    if (near_outside && r.status == SolveStatus::Inaccurate) {
      EXPECT_NE(r.info.message.find("short of lmi.radius"), std::string::npos) << r.info.message;
    } else {
      EXPECT_NE(r.status, SolveStatus::Inaccurate) << c.at("name") << ": " << r.info.message;
      EXPECT_EQ(r.status == SolveStatus::Feasible, expected < 0) << c.at("name");
    }
    EXPECT_NEAR(r.t, expected, 1e-6) << c.at("name");
    std::printf("  %-40s t = %.9f (reference %.9f), %.2f s\n", c.at("name").get<std::string>().c_str(), r.t,
                expected, r.info.seconds);
    ++checked;
  }
  EXPECT_GE(checked, 10);
}

// The certified envelope's ends against the reference's polytopic bisections (CSDP, tolerance
// 1e-5), through largest_scale.
TEST(PolytopicReference, LargestScaleBracketsTheReferenceFrontiers) {
  ScaleSearchSettings settings;
  settings.tol = 1e-5;
  int checked = 0;
  const json forms = reference_forms();
  for (const json& f : forms.at("frontiers")) {
    if (f.at("rate_bound") != "polytopic") continue;
    json eps = f.at("eps");
    json doc = {{"airframe", paper_airframe()},
                {"lmi", {{"epsilon", eps}, {"form", f.at("form")}, {"rate_bound", "polytopic"}}}};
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
    const LargestScale s = largest_scale(doc, key, 0.01, f.at("scale") == "attitude" ? 2.0 : 1.0, settings);
    ASSERT_TRUE(s.found) << f.dump();
    EXPECT_GE(s.scale_lo * base, f.at("scale_lo").get<double>() - 2e-5) << f.dump();
    EXPECT_LE(s.scale_lo * base, f.at("scale_hi").get<double>() + 1e-6) << f.dump();
    std::printf("  %s %s: %.6f (reference [%.6f, %.6f])\n", f.at("scale").get<std::string>().c_str(),
                f.at("form").get<std::string>().c_str(), s.scale_lo * base, f.at("scale_lo").get<double>(),
                f.at("scale_hi").get<double>());
    ++checked;
  }
  EXPECT_EQ(checked, 4);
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

const json& feasible_certificate() {
  static const json cert = to_json(synthesise(problem_from_json(paper_polytopic(0.3))).certificate);
  return cert;
}

const json& infeasible_certificate() {
  static const json cert = to_json(synthesise(problem_from_json(paper_polytopic(1.5))).certificate);
  return cert;
}

TEST(PolytopicVerify, HonestCertificatesAreValid) {
  const json& cert = feasible_certificate();
  EXPECT_EQ(cert["status"], "feasible");
  EXPECT_EQ(cert["lmi_data"]["rate_bound"], "polytopic");
  ASSERT_EQ(cert["lmi_data"]["vertices"].size(), 64u);
  EXPECT_EQ(cert["lmi_data"]["vertices"][1]["name"], "M[+++++-]");
  EXPECT_EQ(cert["lmi_data"]["vertices"][1]["rates"], json({0.3, 0.3, 0.3, 0.3, 0.3, -0.3}));
  EXPECT_TRUE(cert["variables"]["epsilon"][2].is_null());
  EXPECT_TRUE(cert["variables"]["epsilon"][3].is_null());
  EXPECT_NEAR(cert["t"].get<double>(), -0.9951420862452496, 1e-6);  // reference_forms.json
  const Verdict v = verify_json(cert);
  EXPECT_TRUE(v.valid) << failed_checks(v);
  // Reading back and writing again gives the same file.
  EXPECT_EQ(to_json(certificate_from_json(cert)), cert);

  const json& bad = infeasible_certificate();
  EXPECT_EQ(bad["status"], "infeasible");
  // 64 M, P, P1-eps5, P3-eps6, gamma and the four bounds of the free eps5, eps6 (counted by hand)
  EXPECT_EQ(bad["dual"]["blocks"].size(), 64u + 4u + 4u);
  const Verdict w = verify_json(bad);
  EXPECT_TRUE(w.valid) << failed_checks(w);
}

// Just outside the frontier the primal-dual method's dual blocks of the active vertices lie on
// the boundary of the cone (lambda_min ~ 1e-16 tr Z_k, below the verifier's Cholesky rounding
// ~ gamma_33 tr Z_k): synth used to claim "infeasible" at lmi.radius 1e6 with a dual the verifier
// could not prove positive semidefinite. Whatever synth claims now, verify must accept: an
// infeasible claim only with a dual the rigorous check proves (t* from reference_forms.json).
TEST(PolytopicVerify, NearFrontierInfeasibleClaimsAreProvenAtASmallerRadius) {
  int decided = 0;
  const json forms = reference_forms();  // named: a range-for over a temporary's member dangles
  for (const json& c : forms.at("cases")) {
    const std::string name = c.at("name");
    if (name.find("polytopic") == std::string::npos || name.find("near_frontier_outside") == std::string::npos) continue;
    json problem = c.at("problem");
    problem["lmi"]["radius"] = 1e6;
    const json cert = to_json(synthesise(problem_from_json(problem)).certificate);
    EXPECT_NEAR(cert["t"].get<double>(), c.at("t_star").get<double>(), 1e-6) << name;
    EXPECT_NE(cert["status"], "feasible") << name;
    if (cert["status"] != "infeasible") {
      std::printf("  %s: %s (%s)\n", name.c_str(), cert["status"].dump().c_str(), cert["solver"]["message"].dump().c_str());
      continue;
    }
    ++decided;
    const Verdict v = verify_json(cert);
    EXPECT_TRUE(v.valid) << name << ": " << failed_checks(v);
  }
  // The paper-form case's dual reaches ~2e6 > 1e6 (its estimate before the lift): decided.
  EXPECT_GE(decided, 1);
}

// Phase 2 of a polytopic LMI: analytic-center converges from the feasp point, and its point
// is strictly feasible (phase 1's t* is the reference's, the certificate verifies); max-decay,
// whose barrier path crawls on the 64 blocks (it stopped at Ipopt's iteration limit after 273
// Newton iterations on this problem), is refused before any work, naming the field.
TEST(PolytopicVerify, AnalyticCentreConvergesAndMaxDecayIsRefused) {
  json doc = paper_polytopic(0.3);
  doc["lmi"]["objective"] = "analytic-center";
  const json cert = to_json(synthesise(problem_from_json(doc)).certificate);
  EXPECT_EQ(cert["status"], "feasible");
  const Verdict v = verify_json(cert);
  EXPECT_TRUE(v.valid) << failed_checks(v);

  const Lmi lmi = build_lmi(problem_from_json(paper_polytopic(0.3)).lmi);
  try {
    (void)solve_lmi(lmi, Objective::MaxDecay);
    ADD_FAILURE() << "max-decay of a polytopic LMI was not refused";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path(), "/lmi/objective");
    EXPECT_NE(std::string(e.what()).find("analytic-center"), std::string::npos) << e.what();
  }
}

TEST(PolytopicVerify, RemovedVertexBlockRejected) {
  json cert = feasible_certificate();
  cert["blocks"].erase(17);
  cert["lmi_data"]["vertices"].erase(17);
  const Verdict v = verify_json(cert);
  EXPECT_FALSE(v.valid);
  EXPECT_NE(failed_checks(v).find("vertices"), std::string::npos) << failed_checks(v);
  EXPECT_NE(failed_checks(v).find("blocks"), std::string::npos) << failed_checks(v);
  // Only the block list shortened: the block check still catches it.
  json only_blocks = feasible_certificate();
  only_blocks["blocks"].erase(5);
  EXPECT_NE(failed_checks(verify_json(only_blocks)).find("blocks"), std::string::npos);
  // An infeasible certificate with one dual block removed.
  json dual = infeasible_certificate();
  dual["dual"]["blocks"].erase(3);
  const Verdict w = verify_json(dual);
  EXPECT_FALSE(w.valid);
  EXPECT_NE(failed_checks(w).find("dual"), std::string::npos) << failed_checks(w);
}

TEST(PolytopicVerify, EditedVertexValuesRejected) {
  json cert = feasible_certificate();
  cert["lmi_data"]["vertices"][9]["rates"][3] = 0.29;
  const Verdict v = verify_json(cert);
  EXPECT_FALSE(v.valid);
  EXPECT_NE(failed_checks(v).find("vertices"), std::string::npos) << failed_checks(v);
  // A number recorded for the unused eps3.
  json eps = feasible_certificate();
  eps["variables"]["epsilon"][2] = 1.0;
  EXPECT_NE(failed_checks(verify_json(eps)).find("epsilon"), std::string::npos);
}

TEST(PolytopicVerify, EnlargedRateBoxRejectedEvenWithTheDigestRecomputed) {
  json cert = feasible_certificate();
  cert["problem"]["lmi"]["lipschitz"]["rates"] = {1.5, 1.5, 1.5};
  cert["problem_sha256"] = problem_digest(cert["problem"]);
  const Verdict v = verify_json(cert);
  EXPECT_FALSE(v.valid);
  EXPECT_NE(failed_checks(v).find("form"), std::string::npos) << failed_checks(v);
  // The recorded box and vertices enlarged too: the LMI at the re-formed vertices fails.
  cert["lmi_data"]["rates"] = {1.5, 1.5, 1.5};
  const LmiParams big = problem_from_json(cert["problem"]).lmi;
  json vertices = json::array();
  for (const RateVertex& v : rate_vertices(big)) vertices.push_back({{"name", v.name}, {"rates", v.rates}});
  cert["lmi_data"]["vertices"] = vertices;
  cert["lmi_data"]["M2"] = big.M2;
  const Verdict w = verify_json(cert);
  EXPECT_FALSE(w.valid);
  EXPECT_NE(failed_checks(w).find("lmi-M"), std::string::npos) << failed_checks(w);
}

}  // namespace
}  // namespace helisynth
