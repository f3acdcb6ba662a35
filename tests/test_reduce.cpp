// The n = 1 symmetry reduction (src/reduce.hpp): a reduced solve lifted to n channels and the
// full solve (SolverSettings::reduce = false) are two routes to the same t*, and both
// certificates must pass the verifier's full 10n x 10n proofs.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "helisynth/certificate.hpp"
#include "helisynth/lmi.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/solve.hpp"
#include "helisynth/verify.hpp"
#include "solver/reduce.hpp"
#include "support/lmi_fixtures.hpp"

namespace helisynth {
namespace {

using nlohmann::json;

struct Case {
  std::string name;
  json lmi;  // the problem's "lmi" object without channels
  bool feasible;
};

// Feasibility from independent routes: M2 >= 1/4 is infeasible for every eps (closed form in
// scripts/reference_lmi.py); M1 = M2 = 0.01 with the eps free (t* = -5.72610) and with the
// fixed eps below (t* = -5.01356) are feasible by `reference_lmi.py solve` (cvxopt).
std::vector<Case> cases() {
  const json free = {{"min", 0.01}, {"max", 1000}};
  return {
      {"printed-fixed-eps", {{"M1", 0.2}, {"M2", 0.3}, {"epsilon", {1, 1, 1, 1, 1, 1}}}, false},
      {"printed-free-eps", {{"M1", 0.2}, {"M2", 0.3}, {"epsilon", free}}, false},
      {"small-free-eps", {{"M1", 0.01}, {"M2", 0.01}, {"epsilon", free}}, true},
      {"small-fixed-eps", {{"M1", 0.01}, {"M2", 0.01}, {"epsilon", {1000, 1000, 500, 900, 150, 270}}}, true},
      {"printed-as-printed", {{"M1", 0.2}, {"M2", 0.3}, {"epsilon", {1, 1, 1, 1, 1, 1}}, {"layout", "as-printed"}},
       false},
      {"small-as-printed", {{"M1", 0.01}, {"M2", 0.01}, {"epsilon", free}, {"layout", "as-printed"}}, true},
      // The sound form (MODEL.md 4b) with typed-in data. Its worked example is feasible
      // (t* = -0.670445, CVXOPT and CSDP). The sound M contains the corrected (31) plus
      // (eps7 + eps8) delta^2 I >= 0 in Pi22 as its leading 10 x 10 blocks, so it is infeasible
      // wherever the paper form is: the printed data, fixed or free eps.
      {"sound-worked-example",
       {{"form", "sound"}, {"M1", 0.0}, {"M2", 0.009519262}, {"delta", 0.1430098},
        {"epsilon", {1, 1, free, free, free, free, free, free}}},
       true},
      {"sound-printed-fixed-eps",
       {{"form", "sound"}, {"M1", 0.2}, {"M2", 0.3}, {"delta", 0.1}, {"epsilon", {1, 1, 1, 1, 1, 1, 1, 1}}}, false},
      {"sound-printed-free-eps", {{"form", "sound"}, {"M1", 0.2}, {"M2", 0.3}, {"delta", 0.1}, {"epsilon", free}}, false},
  };
}

json problem_doc(const Case& c, int n) {
  json lmi = c.lmi;
  lmi["channels"] = n;
  return {{"name", c.name},
          {"airframe", {{"mass", 8}, {"gravity", 9.81}, {"inertia", {0.26, 0.35, 0.29}}}},
          {"lmi", lmi}};
}

// The verifier's verdict on the certificate synth would write for this result.
Verdict verdict_of(const Problem& problem, const Lmi& lmi, const SolveResult& r) {
  const Certificate cert = make_certificate(problem, lmi, Objective::Feasibility, r, false);
  VerifyOptions o;
  o.replay = false;
  return verify_certificate(to_json(cert), o);
}

std::string failures(const Verdict& v) {
  std::string s;
  for (const Check& c : v.checks)
    if (!c.passed) s += c.name + ": " + c.detail + "; ";
  return s;
}

TEST(Reduce, ReducedAndFullAgreeAndBothVerify) {
  SolverSettings full_settings;
  full_settings.reduce = false;
  for (const Case& c : cases()) {
    for (int n : {1, 2, 4, 8}) {
      const std::string what = c.name + ", n = " + std::to_string(n);
      const Problem problem = problem_from_json(problem_doc(c, n));
      const Lmi lmi = build_lmi(problem.lmi);
      const SolveResult reduced = solve_lmi(lmi, Objective::Feasibility);
      const SolveResult full = solve_lmi(lmi, Objective::Feasibility, full_settings);
      EXPECT_EQ(reduced.info.reduced, n >= 2) << what;
      EXPECT_FALSE(full.info.reduced) << what;
      ASSERT_NE(reduced.status, SolveStatus::Inaccurate) << what << ": " << reduced.info.message;
      ASSERT_NE(full.status, SolveStatus::Inaccurate) << what << ": " << full.info.message;
      EXPECT_EQ(reduced.status == SolveStatus::Feasible, c.feasible) << what;
      EXPECT_EQ(full.status, reduced.status) << what;
      EXPECT_NEAR(reduced.t, full.t, 1e-6) << what;
      EXPECT_EQ(reduced.x.size(), lmi.variables.count) << what;
      if (!c.feasible) {
        EXPECT_EQ(reduced.dual.size(), lmi.blocks.size()) << what;
      }
      const Verdict vr = verdict_of(problem, lmi, reduced);
      EXPECT_TRUE(vr.valid) << what << " (reduced): " << failures(vr);
      const Verdict vf = verdict_of(problem, lmi, full);
      EXPECT_TRUE(vf.valid) << what << " (full): " << failures(vf);
    }
  }
}

// At the lifted point every block is the reduced block (x) I_n (or the same 1 x 1 block):
// the largest eigenvalues, computed from the full blocks, are the reduced ones.
TEST(Reduce, LiftedPointHasTheReducedEigenvalues) {
  const LmiParams p = test::feasible_params(3);
  const Lmi full = build_lmi(p);
  const Lmi reduced = detail::reduce_lmi(full);
  SolverSettings s;
  s.reduce = false;
  const SolveResult r1 = solve_lmi(reduced, Objective::Feasibility, s);  // weighted n = 1 system
  const SolveResult lifted = solve_lmi(full, Objective::Feasibility);
  ASSERT_EQ(r1.lambda_max.size(), lifted.lambda_max.size());
  for (std::size_t k = 0; k < r1.lambda_max.size(); ++k)
    EXPECT_NEAR(r1.lambda_max[k], lifted.lambda_max[k], 1e-12 * std::max(1.0, std::abs(r1.lambda_max[k])))
        << full.blocks[k].name;
}

// The reduction covers the phase-2 objectives: the full problem's max-decay optimum and
// analytic centre are isotropic (unique or invariant), so both routes agree on gamma.
TEST(Reduce, PhaseTwoObjectivesAgreeWithTheFullSolve) {
  const LmiParams p = test::feasible_params(2);
  const Lmi lmi = build_lmi(p);
  SolverSettings full;
  full.reduce = false;
  for (Objective obj : {Objective::MaxDecay, Objective::AnalyticCenter}) {
    const SolveResult a = solve_lmi(lmi, obj);
    const SolveResult b = solve_lmi(lmi, obj, full);
    ASSERT_EQ(a.status, SolveStatus::Feasible) << a.info.message;
    ASSERT_EQ(b.status, SolveStatus::Feasible) << b.info.message;
    EXPECT_NEAR(a.gamma, b.gamma, 1e-5 * std::max(1.0, std::abs(b.gamma))) << to_string(obj);
    if (obj == Objective::AnalyticCenter) {
      EXPECT_LT((a.x - b.x).lpNorm<Eigen::Infinity>(), 1e-5 * std::max(1.0, b.x.lpNorm<Eigen::Infinity>()));
    }
  }
}

// Hand-made or modified systems are not LMI (31) and are solved as given.
TEST(Reduce, OnlyTheExactBuilderOutputIsReduced) {
  LmiParams p;
  p.channels = 2;
  Lmi lmi = build_lmi(p);
  EXPECT_TRUE(detail::is_reducible(lmi));
  lmi.blocks[0].F0(0, 1) = lmi.blocks[0].F0(1, 0) = 1e-3;  // breaks the symmetry
  EXPECT_FALSE(detail::is_reducible(lmi));
  p.channels = 1;
  EXPECT_FALSE(detail::is_reducible(build_lmi(p)));
}

int run(const std::string& args) {
  const std::string cmd = std::string(HELISYNTH_BINARY) + " " + args + " >/dev/null 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// synth with and without --no-reduce: both certificates pass `helisynth verify` and carry the
// same t* (to the gap tolerance), for the paper's problem (infeasible) and the default one.
TEST(ReduceCli, SynthWithAndWithoutReductionVerify) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("helisynth-reduce-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  for (const auto& [name, code] : {std::pair<std::string, int>{"aerospace2023", 1}, {"default", 0}}) {
    const std::string problem = std::string(HELISYNTH_SOURCE_DIR) + "/problems/" + name + ".json";
    double t[2];
    for (int full = 0; full < 2; ++full) {
      const fs::path cert = dir / (name + std::to_string(full) + ".cert.json");
      EXPECT_EQ(run("synth " + problem + " -q --no-replay -o " + cert.string() + (full ? " --no-reduce" : "")), code)
          << name;
      EXPECT_EQ(run("verify " + cert.string() + " --no-replay"), 0) << name << (full ? " (full)" : " (reduced)");
      std::ifstream in(cert);
      t[full] = json::parse(in).at("t").get<double>();
    }
    EXPECT_NEAR(t[0], t[1], 1e-6) << name;
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace helisynth
