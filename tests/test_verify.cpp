// The verifier (issue 3, `helisynth verify`). Certificates are built through the library the way
// synth builds them; every expected number comes from a route independent of the verifier:
// Eigen's symmetric eigensolver for the definiteness margins, the solver's own t* (at the feasp
// optimum the active blocks sit at t*, and weak duality bounds sum <Z, F0> by t*), and
// hand-made tampering whose effect on each check is known in advance.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "helisynth/certificate.hpp"
#include "helisynth/closed_loop.hpp"
#include "helisynth/error.hpp"
#include "helisynth/lipschitz.hpp"
#include "helisynth/lmi.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/solve.hpp"
#include "helisynth/verify.hpp"
#include "support/cli.hpp"

namespace helisynth {
namespace {

using Eigen::MatrixXd;
using nlohmann::json;

// ---------------------------------------------------------------------------------------------
// Problems and certificates.

json airframe() { return {{"mass", 8}, {"gravity", 9.81}, {"inertia", {0.26, 0.35, 0.29}}}; }

// LMI (31) with small Lipschitz bounds and every eps free: strictly feasible, t* ~ -5.7.
json feasible_problem() {
  return {{"name", "feasible-no-scenario"},
          {"airframe", airframe()},
          {"lmi", {{"M1", 0.01}, {"M2", 0.01}, {"epsilon", {{"min", 0.01}, {"max", 1000}}}}}};
}

// The same LMI with the paper's controller and reference, started close to the reference with
// the observer at alpha(0) (so e2(0) = 0). eps1, eps2 are fixed to 1: left free they go to
// their upper bound 1000, and the controller terms (eps1/2) f1^T Theta1 e1 and
// (eps2/2) A A^T Theta3 e2 then make the closed loop too stiff for RK4 at the step 1e-3.
json scenario_problem() {
  const json free = {{"min", 0.01}, {"max", 1000}};
  return {{"name", "feasible-with-scenario"},
          {"airframe", airframe()},
          {"lmi", {{"M1", 0.01}, {"M2", 0.01}, {"epsilon", {1, 1, free, free, free, free}}}},
          {"controller",
           {{"law", "blf"},
            {"k1", 2},
            {"k2", 1.5},
            {"kb1", {1, 0.5, 0.5, 0.5}},
            {"kb2", {0.8, 0.3, 0.3, 0.8}}}},
          {"scenario",
           {{"reference",
             {{{"offset", 6}},
              {{"amplitude", 0.25}, {"frequency", 0.5}},
              {{"amplitude", 0.2}, {"frequency", 0.3}},
              {{"amplitude", 0.6}, {"frequency", 0.4}}}},
            {"initial_state", {5.8, 0.05, 0.05, 0.05, 0, 0.05, 0.05, 0.05}},
            {"observer_init", "alpha"},
            {"horizon", 20},
            {"step", 0.001}}}};
}

json paper_problem() {
  return read_json_file(std::string(HELISYNTH_SOURCE_DIR) + "/problems/aerospace2023.json");
}

struct Built {
  json certificate;
  SolveResult result;
};

// The certificate synth writes for `doc`: solve, unpack, gains for a feasible result, the dual
// for an infeasible one, and the replay summary when the problem has a closed loop.
Built build_certificate(const json& doc) {
  const Problem problem = problem_from_json(doc);
  const Lmi lmi = build_lmi(problem.lmi);
  Built b;
  b.result = solve_lmi(lmi, problem.lmi.objective);
  const SolveResult& res = b.result;
  const Certificate cert = make_certificate(problem, lmi, problem.lmi.objective, res);
  b.certificate = to_json(cert);
  return b;
}

// Solved once per test binary: each solve takes a few hundred milliseconds.
const Built& feasible() {
  static const Built b = build_certificate(feasible_problem());
  return b;
}
const Built& with_scenario() {
  static const Built b = build_certificate(scenario_problem());
  return b;
}
const Built& paper() {
  static const Built b = build_certificate(paper_problem());
  return b;
}

// ---------------------------------------------------------------------------------------------
// Reading verdicts.

const Check* find(const Verdict& v, const std::string& name) {
  for (const Check& c : v.checks)
    if (c.name == name) return &c;
  return nullptr;
}

std::set<std::string> failed(const Verdict& v) {
  std::set<std::string> out;
  for (const Check& c : v.checks)
    if (!c.passed) out.insert(c.name);
  return out;
}

std::string report(const Verdict& v) { return to_json(v).dump(2); }

// The number after `label` in a check's detail ("proven margin 5.669e+00 ...").
double number_after(const Check& c, const std::string& label) {
  const auto pos = c.detail.find(label);
  if (pos == std::string::npos) return std::nan("");
  return std::strtod(c.detail.c_str() + pos + label.size(), nullptr);
}

Verdict verify(const json& cert, VerifyOptions options = {}) {
  return verify_certificate(cert, options);
}

void rehash(json& cert) { cert["problem_sha256"] = problem_digest(cert["problem"]); }

double lambda_min(const MatrixXd& A) {
  return Eigen::SelfAdjointEigenSolver<MatrixXd>(A, Eigen::EigenvaluesOnly).eigenvalues()(0);
}

MatrixXd matrix_of(const json& j) {
  MatrixXd M(j.size(), j[0].size());
  for (std::size_t i = 0; i < j.size(); ++i)
    for (std::size_t k = 0; k < j[0].size(); ++k) M(i, k) = j[i][k].get<double>();
  return M;
}

json json_of(const MatrixXd& M) {
  json rows = json::array();
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    json row = json::array();
    for (Eigen::Index k = 0; k < M.cols(); ++k) row.push_back(M(i, k));
    rows.push_back(row);
  }
  return rows;
}

const std::vector<std::string> kFeasibleChecks = {
    "digest", "problem",     "status",      "form",        "lmi-data",  "variables", "epsilon", "radius",
    "lmi-M",  "lmi-P",       "lmi-P1-eps5", "lmi-P3-eps6", "gamma",     "blocks",    "t",
    "gains",  "replay",      "objective",   "solver",      "claim"};

// ---------------------------------------------------------------------------------------------
// Feasible certificates.

TEST(VerifyFeasible, HonestCertificateAcceptedWithProvenMargins) {
  const Built& b = feasible();
  ASSERT_EQ(b.result.status, SolveStatus::Feasible);
  // cvxopt (tests/data/reference_tstar.json, small_M_0.01_eps_free_all_n4_corrected).
  EXPECT_NEAR(b.result.t, -5.726100146890878, 1e-6);
  const Verdict v = verify(b.certificate);
  ASSERT_TRUE(v.valid) << report(v);
  EXPECT_EQ(v.status, "feasible");
  std::vector<std::string> names;
  for (const Check& c : v.checks) names.push_back(c.name);
  EXPECT_EQ(names, kFeasibleChecks);

  // The proven margin is a lower bound on -lambda_max(M), and a tight one: Eigen's eigensolver
  // (another algorithm than the verifier's shifted Cholesky) gives the value it bounds, and at
  // the feasp optimum that value is -t*.
  const Certificate cert = certificate_from_json(b.certificate);
  const Problem problem = problem_from_json(cert.problem);
  const double margin_M = lambda_min(-assemble_M(cert.decision, problem.lmi));
  EXPECT_NEAR(margin_M, -b.result.t, 1e-6);
  const double proven_M = number_after(*find(v, "lmi-M"), "proven margin ");
  EXPECT_GT(proven_M, 0.0);
  EXPECT_LE(proven_M, margin_M);
  EXPECT_GE(proven_M, 0.98 * margin_M);

  const Decision& d = cert.decision;
  MatrixXd P(8, 8);
  P << d.P1, d.P2, d.P2.transpose(), d.P3;
  const double proven_P = number_after(*find(v, "lmi-P"), "proven margin ");
  EXPECT_LE(proven_P, lambda_min(P));
  EXPECT_GE(proven_P, 0.98 * lambda_min(P));
  const double margin_P1 = lambda_min(d.P1 - d.epsilon[4] * MatrixXd::Identity(4, 4));
  const double proven_P1 = number_after(*find(v, "lmi-P1-eps5"), "proven margin ");
  EXPECT_LE(proven_P1, margin_P1);
  EXPECT_GE(proven_P1, 0.98 * margin_P1);
  EXPECT_EQ(find(v, "replay")->detail, "no scenario: nothing to replay");
}

TEST(VerifyFeasible, VerdictJsonListsEveryCheck) {
  const Verdict v = verify(feasible().certificate);
  const json j = to_json(v);
  EXPECT_EQ(j.at("valid"), true);
  EXPECT_EQ(j.at("status"), "feasible");
  ASSERT_EQ(j.at("checks").size(), kFeasibleChecks.size());
  for (std::size_t i = 0; i < kFeasibleChecks.size(); ++i) {
    EXPECT_EQ(j["checks"][i].at("name"), kFeasibleChecks[i]);
    EXPECT_EQ(j["checks"][i].at("passed"), true);
    EXPECT_TRUE(j["checks"][i].at("detail").is_string());
  }
}

// A relative 1e-6 change of one diagonal entry of P1 keeps every block comfortably definite
// (margins ~5.7), so the LMI checks still pass; L1 = P1^-1 X no longer matches, and the
// reported lambda_max(M) and t (the solver's, at the untampered point) no longer lie in the
// enclosure proven at the tampered point.
TEST(VerifyFeasible, SmallPerturbationOfP1BreaksOnlyTheGainsAndTheReportedNumbers) {
  json cert = feasible().certificate;
  cert["variables"]["P1"][0][0] = cert["variables"]["P1"][0][0].get<double>() * (1 + 1e-6);
  const Verdict v = verify(cert);
  EXPECT_FALSE(v.valid);
  EXPECT_EQ(failed(v), (std::set<std::string>{"gains", "blocks", "t"})) << report(v);
  const MatrixXd M = assemble_M(unpack(build_lmi(problem_from_json(cert["problem"]).lmi),
                                       pack(build_lmi(problem_from_json(cert["problem"]).lmi),
                                            certificate_from_json(cert).decision)),
                                problem_from_json(cert["problem"]).lmi);
  const double moved = -lambda_min(-M);
  const double reported = cert["blocks"][0]["lambda_max"].get<double>();
  EXPECT_GT(std::fabs(moved - reported), 1e-8 * M.cwiseAbs().maxCoeff());
  // L1_00 = X_00 / P1_00 for the diagonal solution of this symmetric problem: relative 1e-6.
  EXPECT_NEAR(number_after(*find(v, "gains"), "|P1^-1 X|_F = "), 0.5e-6, 0.1e-6);
}

// P1_00 below eps5 makes P1 - eps5 I indefinite; far below, [[P1, P2], [P2^T, P3]] and M too.
TEST(VerifyFeasible, LargePerturbationOfP1BreaksTheLmi) {
  json cert = feasible().certificate;
  cert["variables"]["P1"][0][0] = -1.0;
  const Certificate c = certificate_from_json(cert);
  const Problem problem = problem_from_json(c.problem);
  ASSERT_LT(lambda_min(-assemble_M(c.decision, problem.lmi)), 0.0);
  const Verdict v = verify(cert);
  EXPECT_EQ(failed(v), (std::set<std::string>{"lmi-M", "lmi-P", "lmi-P1-eps5", "gains"}))
      << report(v);
}

// One off-diagonal entry of P1 alone makes it unsymmetric: not a point of the LMI at all.
TEST(VerifyFeasible, UnsymmetricP1Rejected) {
  json cert = feasible().certificate;
  cert["variables"]["P1"][0][1] = 1e-3;
  const Verdict v = verify(cert);
  EXPECT_EQ(failed(v), std::set<std::string>{"variables"}) << report(v);
  EXPECT_EQ(find(v, "lmi-M"), nullptr);
}

TEST(VerifyFeasible, VariablesOfAnotherSizeRejected) {
  json cert = feasible().certificate;
  for (const char* name : {"P1", "P2", "P3", "X", "Y"}) {
    cert["variables"][name] = json_of(matrix_of(cert["variables"][name]).topLeftCorner(3, 3));
  }
  cert["gains"] = nullptr;
  const Verdict v = verify(cert);
  EXPECT_EQ(failed(v), std::set<std::string>{"variables"}) << report(v);
  EXPECT_NE(find(v, "variables")->detail.find("4 channels"), std::string::npos);
}

TEST(VerifyFeasible, SmallPerturbationOfXBreaksOnlyTheGains) {
  json cert = feasible().certificate;
  cert["variables"]["X"][2][2] = cert["variables"]["X"][2][2].get<double>() * (1 + 1e-6);
  const Verdict v = verify(cert);
  EXPECT_EQ(failed(v), std::set<std::string>{"gains"}) << report(v);
  EXPECT_NEAR(number_after(*find(v, "gains"), "|P1^-1 X|_F = "), 0.5e-6, 0.1e-6);
}

// Pi11 = -sym(X) + ...: a large negative X_00 makes the (1,1) diagonal entry of M positive.
TEST(VerifyFeasible, LargePerturbationOfXBreaksM) {
  json cert = feasible().certificate;
  cert["variables"]["X"][0][0] = -1e3;
  const Verdict v = verify(cert);
  EXPECT_EQ(failed(v), (std::set<std::string>{"lmi-M", "gains"})) << report(v);
}

TEST(VerifyFeasible, PerturbedL1Rejected) {
  for (const double factor : {1 + 1e-6, 2.0}) {
    json cert = feasible().certificate;
    cert["gains"]["L1"][1][1] = cert["gains"]["L1"][1][1].get<double>() * factor;
    const Verdict v = verify(cert);
    EXPECT_EQ(failed(v), std::set<std::string>{"gains"}) << factor << "\n" << report(v);
    // For L1 = l I (this problem treats its 4 channels alike): |dL1|_F = (factor - 1) l and
    // |L1|_F = 2 l.
    EXPECT_NEAR(number_after(*find(v, "gains"), "|P1^-1 X|_F = "), (factor - 1) / 2,
                1e-3 * (factor - 1));
  }
}

TEST(VerifyFeasible, GainToleranceIsTheOption) {
  json cert = feasible().certificate;
  cert["gains"]["L1"][1][1] = cert["gains"]["L1"][1][1].get<double>() * (1 + 1e-7);
  VerifyOptions loose;
  loose.gain_rtol = kMaxGainRtol;
  EXPECT_TRUE(verify(cert, loose).valid);
  // Above 1e-6 (issue 19 item 5) the gains are not checked, which fails the check.
  loose.gain_rtol = 1e-5;
  const Verdict v = verify(cert, loose);
  EXPECT_EQ(failed(v), std::set<std::string>{"gains"}) << report(v);
  EXPECT_EQ(find(v, "gains")->detail, "tolerance 1.000e-05 is outside (0, 1.000e-06]: the gains were not checked");
}

TEST(VerifyFeasible, MissingGainsRejected) {
  json cert = feasible().certificate;
  cert["gains"] = nullptr;
  const Verdict v = verify(cert);
  EXPECT_EQ(failed(v), std::set<std::string>{"gains"}) << report(v);
}

TEST(VerifyFeasible, EpsilonOutsideItsIntervalRejected) {
  json cert = feasible().certificate;
  cert["variables"]["epsilon"][2] = 1000.5;  // eps3 is free in [0.01, 1000]
  const Verdict v = verify(cert);
  EXPECT_TRUE(failed(v).count("epsilon")) << report(v);
  EXPECT_NE(find(v, "epsilon")->detail.find("eps3"), std::string::npos);
}

TEST(VerifyFeasible, GammaNotPositiveRejected) {
  json cert = feasible().certificate;
  cert["variables"]["gamma"] = -1e-3;
  const Verdict v = verify(cert);
  EXPECT_TRUE(failed(v).count("gamma")) << report(v);
}

TEST(VerifyFeasible, ChangedMassRejectedByTheDigest) {
  json cert = feasible().certificate;
  cert["problem"]["airframe"]["mass"] = 9;
  const Verdict v = verify(cert);
  EXPECT_EQ(failed(v), std::set<std::string>{"digest"}) << report(v);
  EXPECT_NE(find(v, "digest")->detail.find("differs"), std::string::npos);
}

// A forger who also rewrites the digest has a certificate for another problem: the mass does
// not enter LMI (31), so it proves that problem, and only --problem can tell.
TEST(VerifyFeasible, RehashedChangedMassCaughtByProblemOption) {
  json cert = feasible().certificate;
  cert["problem"]["airframe"]["mass"] = 9;
  rehash(cert);
  EXPECT_TRUE(verify(cert).valid);
  VerifyOptions o;
  o.problem = feasible_problem();
  const Verdict v = verify(cert, o);
  EXPECT_EQ(failed(v), std::set<std::string>{"digest"}) << report(v);
  EXPECT_NE(find(v, "digest")->detail.find("/airframe/mass"), std::string::npos)
      << find(v, "digest")->detail;
}

TEST(VerifyFeasible, ProblemOptionSameAcceptedDifferentRejected) {
  VerifyOptions same;
  same.problem = feasible_problem();
  EXPECT_TRUE(verify(feasible().certificate, same).valid);
  VerifyOptions other;
  other.problem = paper_problem();
  const Verdict v = verify(feasible().certificate, other);
  EXPECT_EQ(failed(v), std::set<std::string>{"digest"}) << report(v);
  EXPECT_NE(find(v, "digest")->detail.find("--problem"), std::string::npos);
}

TEST(VerifyFeasible, InvalidEmbeddedProblemFailsTheProblemCheck) {
  json cert = feasible().certificate;
  cert["problem"]["airframe"]["mass"] = -8;
  rehash(cert);
  const Verdict v = verify(cert);
  EXPECT_EQ(failed(v), std::set<std::string>{"problem"}) << report(v);
  EXPECT_NE(find(v, "problem")->detail.find("/airframe/mass"), std::string::npos);
  EXPECT_EQ(find(v, "lmi-M"), nullptr);
}

TEST(VerifyFeasible, InaccurateStatusProvesNothing) {
  json cert = feasible().certificate;
  cert["status"] = "inaccurate";
  const Verdict v = verify(cert);
  EXPECT_EQ(failed(v), std::set<std::string>{"status"}) << report(v);
  EXPECT_EQ(v.status, "inaccurate");
}

// ---------------------------------------------------------------------------------------------
// Replay.

TEST(VerifyReplay, HonestCertificateWithScenarioAccepted) {
  const Built& b = with_scenario();
  ASSERT_EQ(b.result.status, SolveStatus::Feasible);
  ASSERT_TRUE(b.certificate["replay"].at("constraints_held").get<bool>())
      << b.certificate["replay"].dump();
  const Verdict v = verify(b.certificate);
  ASSERT_TRUE(v.valid) << report(v);
  EXPECT_NE(find(v, "replay")->detail.find("every constraint held"), std::string::npos);
  // Assumption 1 at t = 0 gives independent lower bounds on the maxima: |e1_h(0)| = 0.2 with
  // kb1_h = 1, |e1_phi(0)| = 0.05 with kb1_phi = 0.5.
  const json& r = b.certificate["replay"];
  EXPECT_GE(r["max_e1_ratio"][0].get<double>(), 0.2);
  EXPECT_GE(r["max_e1_ratio"][1].get<double>(), 0.1 - 1e-15);
}

TEST(VerifyReplay, TamperedRecordedSummaryRejected) {
  json cert = with_scenario().certificate;
  cert["replay"]["max_e1_ratio"][0] = cert["replay"]["max_e1_ratio"][0].get<double>() * (1 + 1e-6);
  Verdict v = verify(cert);
  EXPECT_EQ(failed(v), std::set<std::string>{"replay"}) << report(v);

  cert = with_scenario().certificate;
  cert["replay"] = nullptr;
  v = verify(cert);
  EXPECT_EQ(failed(v), std::set<std::string>{"replay"}) << report(v);

  cert = with_scenario().certificate;
  cert["replay"]["constraints_held"] = false;
  v = verify(cert);
  EXPECT_EQ(failed(v), std::set<std::string>{"replay"}) << report(v);
}

TEST(VerifyReplay, NoReplayOptionSkipsIt) {
  json cert = with_scenario().certificate;
  cert["replay"] = nullptr;
  VerifyOptions o;
  o.replay = false;
  const Verdict v = verify(cert, o);
  EXPECT_TRUE(v.valid) << report(v);
  EXPECT_EQ(find(v, "replay"), nullptr);
}

// eps1 is fixed by the problem; a certificate may not pick another value (which would also
// change the controller of the replay).
TEST(VerifyReplay, ChangedFixedEpsilonRejected) {
  json cert = with_scenario().certificate;
  cert["variables"]["epsilon"][0] = 1.5;  // the problem fixes eps1 = 1
  const Verdict v = verify(cert);
  EXPECT_TRUE(failed(v).count("epsilon")) << report(v);
  EXPECT_NE(find(v, "epsilon")->detail.find("eps1 = 1.5"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// LMI data from the airframe (lmi.lipschitz): what the certificate records is re-derived.

// scenario_problem() with M1 = 0 and M2 from the airframe over the rate box |w_i| <= rate.
json lipschitz_problem(double rate) {
  json doc = scenario_problem();
  doc["name"] = "lipschitz-box";
  doc["lmi"].erase("M1");
  doc["lmi"].erase("M2");
  doc["lmi"]["lipschitz"] = {{"rates", {rate, rate, rate}}};
  return doc;
}

// At 0.4 rad/s the LMI is feasible and the replay stays inside the box (largest rate about
// 0.6 of it); at 0.2 rad/s the LMI is feasible too but r leaves the box.
const Built& in_box() {
  static const Built b = build_certificate(lipschitz_problem(0.4));
  return b;
}

TEST(VerifyLmiData, CertificateFromTheAirframeAccepted) {
  const Built& b = in_box();
  ASSERT_EQ(b.result.status, SolveStatus::Feasible);
  const Verdict v = verify(b.certificate);
  ASSERT_TRUE(v.valid) << report(v);
  Airframe a;
  a.mass = 8;
  a.inertia << 0.26, 0.35, 0.29;
  EXPECT_EQ(b.certificate["lmi_data"]["M1"].get<double>(), 0.0);
  EXPECT_EQ(b.certificate["lmi_data"]["M2"].get<double>(),
            lipschitz_M2(a, Eigen::Vector3d::Constant(0.4)).M2);
  const json& r = b.certificate["replay"];
  for (int i = 0; i < 3; ++i) EXPECT_LE(r["max_rate_ratio"][i].get<double>(), 1.0);
  // Inside the box the Lipschitz-type bound holds by construction.
  EXPECT_LE(r["max_lipschitz_ratio"].get<double>(), 1.0);
  EXPECT_NE(find(v, "lmi-data")->detail.find("rounded up"), std::string::npos);
}

TEST(VerifyLmiData, RecordedM2BelowTheAirframesRejected) {
  json cert = in_box().certificate;
  cert["lmi_data"]["M2"] = cert["lmi_data"]["M2"].get<double>() * (1 - 1e-9);
  const Verdict v = verify(cert);
  EXPECT_EQ(failed(v), std::set<std::string>{"lmi-data"}) << report(v);
  EXPECT_NE(find(v, "lmi-data")->detail.find("smaller"), std::string::npos);
}

// The recorded box must be the embedded problem's: the "form" check compares the domain.
TEST(VerifyLmiData, ForgedRateBoxRejected) {
  json cert = in_box().certificate;
  cert["lmi_data"]["rates"][2] = 0.3;
  EXPECT_TRUE(failed(verify(cert)).count("form"));
  cert = in_box().certificate;
  cert["lmi_data"]["rates"] = nullptr;
  EXPECT_TRUE(failed(verify(cert)).count("form"));
}

TEST(VerifyLmiData, ReplayThatLeavesTheBoxRejected) {
  const Built b = build_certificate(lipschitz_problem(0.2));
  ASSERT_EQ(b.result.status, SolveStatus::Feasible);
  const json& r = b.certificate["replay"];
  ASSERT_FALSE(r["constraints_held"].get<bool>());
  EXPECT_EQ(r["failure"]["kind"], "domain");
  EXPECT_EQ(r["failure"]["channel"], "r");
  const Verdict v = verify(b.certificate);
  EXPECT_EQ(failed(v), std::set<std::string>{"replay"}) << report(v);
  EXPECT_NE(find(v, "replay")->detail.find("leaves the certified domain"), std::string::npos);
}

TEST(VerifyReplay, LooseRecordedIntegrationSettingsRejected) {
  json cert = with_scenario().certificate;
  cert["replay"]["integration"]["rtol"] = 1e-3;
  const Verdict v = verify(cert);
  EXPECT_EQ(failed(v), std::set<std::string>{"replay"}) << report(v);
  EXPECT_NE(find(v, "replay")->detail.find("looser"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// Infeasibility certificates: the paper's printed instance.

TEST(VerifyInfeasible, HonestCertificateAcceptedWithRadius) {
  const Built& b = paper();
  ASSERT_EQ(b.result.status, SolveStatus::Infeasible);
  EXPECT_NEAR(b.result.t, 0.437, 1e-3);
  const Verdict v = verify(b.certificate);
  const Check* dual = find(v, "dual");
  ASSERT_NE(dual, nullptr) << report(v);
  // Weak duality: F_k(x) <= t I gives <Z_k, F_k(x)> <= t tr Z_k, so with sum_k tr Z_k = 1 (the
  // normalisation of feasp's dual; no hard blocks here) and residuals ~0, sum <Z, F0> <= t*.
  double trace = 0.0;
  for (const DualBlock& z : b.result.dual) trace += z.Z.trace();
  EXPECT_NEAR(trace, 1.0, 1e-9);
  const double c0 = number_after(*dual, "sum <Z,F0> >= ");
  EXPECT_GT(c0, 0.0) << dual->detail;
  EXPECT_LE(c0, b.result.t + 1e-9) << dual->detail;
  EXPECT_GE(number_after(*dual, "proven radius "), 1e9) << dual->detail;
  EXPECT_TRUE(v.valid) << report(v);
  EXPECT_EQ(failed(v), std::set<std::string>{}) << report(v);
}

TEST(VerifyInfeasible, ZWithNegativeEigenvalueRejected) {
  json cert = paper().certificate;
  json& block = cert["dual"]["blocks"][1];  // "P", 8 x 8
  ASSERT_EQ(block["name"], "P");
  MatrixXd Z = matrix_of(block["Z"]);
  Z = (Z + Z.transpose()) * 0.5;
  Z -= (lambda_min(Z) + 1e-3) * MatrixXd::Identity(Z.rows(), Z.cols());
  ASSERT_LT(lambda_min(Z), -0.5e-3);
  block["Z"] = json_of(Z);
  const Verdict v = verify(cert);
  EXPECT_EQ(failed(v), std::set<std::string>{"dual"}) << report(v);
  EXPECT_NE(find(v, "dual")->detail.find("block 1 (P)"), std::string::npos)
      << find(v, "dual")->detail;
}

TEST(VerifyInfeasible, DualBlocksMustMatchTheLmi) {
  json cert = paper().certificate;
  cert["dual"]["blocks"].erase(4);
  Verdict v = verify(cert);
  EXPECT_EQ(failed(v), std::set<std::string>{"dual"}) << report(v);
  cert = paper().certificate;
  cert["dual"]["blocks"][2]["name"] = "P3-eps6";
  v = verify(cert);
  EXPECT_EQ(failed(v), std::set<std::string>{"dual"}) << report(v);
  cert = paper().certificate;
  cert["dual"] = nullptr;
  v = verify(cert);
  EXPECT_EQ(failed(v), std::set<std::string>{"dual"}) << report(v);
}

// The claim is "no strictly feasible x with |x|_2 <= lmi.radius"; the proof reaches |x|_2 <= r.
// lmi.radius does not enter the LMI blocks, so the same Z serves a problem with another radius:
// accepted below r, rejected above it.
TEST(VerifyInfeasible, ProvenRadiusMustCoverTheProblemsRadius) {
  const double r = number_after(*find(verify(paper().certificate), "dual"), "proven radius ");
  ASSERT_GT(r, 0.0);
  json cert = paper().certificate;
  cert["problem"]["lmi"]["radius"] = r / 2;
  rehash(cert);
  Verdict v = verify(cert);
  EXPECT_TRUE(v.valid) << report(v);
  cert["problem"]["lmi"]["radius"] = 2 * r;
  rehash(cert);
  v = verify(cert);
  EXPECT_EQ(failed(v), std::set<std::string>{"dual"}) << report(v);
  EXPECT_NE(find(v, "dual")->detail.find("infeasibility proven only within |x|_2 <= "),
            std::string::npos)
      << find(v, "dual")->detail;
}

// The printed instance is infeasible; claim the opposite with made-up variables (the paper's
// gains with P1 = P3 = 1.5 I, P2 = 0) and the proof of M must fail.
TEST(VerifyInfeasible, FeasibleClaimWithMadeUpVariablesRejected) {
  json cert = paper().certificate;
  const MatrixXd I = MatrixXd::Identity(4, 4);
  cert["status"] = "feasible";
  cert["variables"]["P1"] = json_of(1.5 * I);
  cert["variables"]["P2"] = json_of(MatrixXd::Zero(4, 4));
  cert["variables"]["P3"] = json_of(1.5 * I);
  cert["variables"]["X"] = json_of(1.5 * 1.3839 * I);
  cert["variables"]["Y"] = json_of(1.5 * 2.1097 * I);
  cert["variables"]["gamma"] = 0.1;
  cert["variables"]["epsilon"] = {1, 1, 1, 1, 1, 1};
  cert["gains"] = {{"L1", json_of(1.3839 * I)}, {"L2", json_of(2.1097 * I)}};
  cert["dual"] = nullptr;
  // t* = 0.437 > 0 means some relaxed block has lambda_max >= t* at every point; P1, P3, P and
  // gamma are definite here, so it is M (Eigen's eigensolver agrees).
  const Certificate c = certificate_from_json(cert);
  const double lambda_max_M =
      -lambda_min(-assemble_M(c.decision, problem_from_json(c.problem).lmi));
  EXPECT_GE(lambda_max_M, paper().result.t_lower);
  const Verdict v = verify(cert);
  EXPECT_FALSE(v.valid);
  EXPECT_TRUE(failed(v).count("lmi-M")) << report(v);
  EXPECT_TRUE(failed(v).count("replay")) << report(v);  // h(0) = 5 breaks Assumption 1
  EXPECT_FALSE(failed(v).count("lmi-P")) << report(v);  // P = 1.5 I is definite
  EXPECT_FALSE(failed(v).count("gains")) << report(v);  // and L = P^-1 X holds
}

// ---------------------------------------------------------------------------------------------
// Unreadable certificates throw InputError with the JSON path.

std::string error_path(const json& cert) {
  try {
    verify(cert);
  } catch (const InputError& e) {
    return e.path();
  }
  return "(no error)";
}

TEST(VerifyUnreadable, StructuralErrorsNameTheirPath) {
  json cert = feasible().certificate;
  cert["t"] = "small";
  EXPECT_EQ(error_path(cert), "/t");
  cert = feasible().certificate;
  cert["variables"].erase("X");
  EXPECT_EQ(error_path(cert), "/variables");
  cert = feasible().certificate;
  cert["variables"]["P2"][1][3] = "x";
  EXPECT_EQ(error_path(cert), "/variables/P2/1/3");
  cert = feasible().certificate;
  cert["surplus"] = 1;
  EXPECT_EQ(error_path(cert), "");
  cert = feasible().certificate;
  cert["format_version"] = 3;
  EXPECT_EQ(error_path(cert), "/format_version");
  EXPECT_EQ(error_path(json::array()), "");
}

// ---------------------------------------------------------------------------------------------
// The command line, end to end.

using test::CliRun;
using test::slurp;

using VerifyCli = test::CliTest;

TEST_F(VerifyCli, SynthThenVerify) {
  write("feasible.json", feasible_problem());
  write("scenario.json", scenario_problem());
  ASSERT_EQ(run("synth -q " + path("feasible.json") + " -o " + path("a.cert.json")).code, 0);
  ASSERT_EQ(run("synth -q " + path("scenario.json") + " -o " + path("b.cert.json")).code, 0);

  CliRun r = run("verify " + path("a.cert.json") + " " + path("b.cert.json"));
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("VALID     " + path("a.cert.json")), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("VALID     " + path("b.cert.json")), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("  ok    lmi-M        proven margin "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("  ok    replay       every constraint held"), std::string::npos) << r.out;

  EXPECT_EQ(run("verify " + path("b.cert.json") + " --problem " + path("scenario.json")).code, 0);
  r = run("verify " + path("b.cert.json") + " --problem " + path("feasible.json"));
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("  FAIL  digest"), std::string::npos) << r.out;
}

TEST_F(VerifyCli, RejectedAndUnreadableAmongSeveral) {
  json good = feasible().certificate;
  json bad = good;
  bad["gains"]["L1"][0][0] = bad["gains"]["L1"][0][0].get<double>() * (1 + 1e-6);
  json unreadable = good;
  unreadable["variables"]["gamma"] = "one";
  write("good.json", good);
  write("bad.json", bad);
  write("unreadable.json", unreadable);

  CliRun r = run("verify " + path("good.json") + " " + path("bad.json"));
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("VALID     " + path("good.json")), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("  FAIL  gains"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("REJECTED  " + path("bad.json") + " (failed: gains)"), std::string::npos)
      << r.out;

  r = run("verify " + path("unreadable.json") + " " + path("good.json") + " " + path("bad.json") +
          " " + path("missing.json"));
  EXPECT_EQ(r.code, 2) << r.out << r.err;
  EXPECT_NE(r.out.find("VALID     " + path("good.json")), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("REJECTED  " + path("bad.json")), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("helisynth: error: " + path("unreadable.json") + ": /variables/gamma: "),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("helisynth: error: cannot read " + path("missing.json") + ": "),
            std::string::npos)
      << r.err;

  r = run("verify -q " + path("good.json") + " " + path("bad.json"));
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.out.find("  ok  "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("  FAIL  gains"), std::string::npos) << r.out;
}

TEST_F(VerifyCli, JsonLinesOnePerCertificate) {
  json bad = feasible().certificate;
  bad["problem"]["airframe"]["mass"] = 9;
  write("good.json", feasible().certificate);
  write("bad.json", bad);
  write("garbage.json", json::array());
  const CliRun r = run("verify --json " + path("good.json") + " " + path("bad.json") + " " +
                       path("garbage.json"));
  EXPECT_EQ(r.code, 2) << r.out << r.err;
  std::istringstream lines(r.out);
  std::vector<json> objects;
  for (std::string line; std::getline(lines, line);) objects.push_back(json::parse(line));
  ASSERT_EQ(objects.size(), 3u) << r.out;
  EXPECT_EQ(objects[0].at("file"), path("good.json"));
  EXPECT_EQ(objects[0].at("valid"), true);
  EXPECT_EQ(objects[1].at("valid"), false);
  EXPECT_EQ(objects[1].at("checks").at(0).at("name"), "digest");
  EXPECT_EQ(objects[1].at("checks").at(0).at("passed"), false);
  EXPECT_EQ(objects[2].at("valid"), false);
  EXPECT_TRUE(objects[2].at("error").at("reason").is_string());
}

TEST_F(VerifyCli, BadUsage) {
  EXPECT_EQ(run("verify").code, 2);
  EXPECT_EQ(run("verify --gain-rtol -1 x.json").code, 2);
  write("good.json", feasible().certificate);
  EXPECT_EQ(run("verify " + path("good.json") + " --problem " + path("nope.json")).code, 2);
}

TEST_F(VerifyCli, PaperProblemIsInfeasible) {
  const CliRun s = run("synth -q " + std::string(HELISYNTH_SOURCE_DIR) +
                       "/problems/aerospace2023.json -o " + path("paper.cert.json"));
  EXPECT_EQ(s.code, 1) << s.err;
  const CliRun r = run("verify " + path("paper.cert.json"));
  EXPECT_NE(r.out.find("claims infeasible"), std::string::npos) << r.out;
  EXPECT_EQ(r.code, 0) << r.out;
}

}  // namespace
}  // namespace helisynth
