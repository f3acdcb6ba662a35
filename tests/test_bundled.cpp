// The bundled problems end to end through the library: what the README's main command and the
// comparison with the paper rest on. Reference t* values come from the independent cvxopt
// implementation (tests/data/reference_tstar.json, scripts/reference_lmi.py table).
#include <gtest/gtest.h>

#include <fstream>

#include "helisynth/certificate.hpp"
#include "helisynth/closed_loop.hpp"
#include "helisynth/error.hpp"
#include "helisynth/synthesise.hpp"
#include "helisynth/verify.hpp"

using namespace helisynth;

namespace {

std::string path(const std::string& rel) { return std::string(HELISYNTH_SOURCE_DIR) + "/" + rel; }

double reference_tstar(const std::string& name) {
  std::ifstream in(path("tests/data/reference_tstar.json"));
  const nlohmann::json ref = nlohmann::json::parse(in);
  for (const auto& c : ref.at("cases"))
    if (c.at("name") == name) return c.at("t_star").get<double>();
  ADD_FAILURE() << "no reference case " << name;
  return 0.0;
}

}  // namespace

TEST(Bundled, DefaultProblemIsFeasibleCertifiedAndHoldsItsConstraints) {
  const Problem p = load_problem_file(path("problems/default.json"));
  const Lmi lmi = build_lmi(p.lmi);
  const SolveResult r = solve_lmi(lmi, p.lmi.objective);
  ASSERT_EQ(r.status, SolveStatus::Feasible) << r.info.message;
  EXPECT_NEAR(r.t, reference_tstar("default_problem_n4_corrected"), 1e-6);
  const Certificate c = make_certificate(p, lmi, p.lmi.objective, r);
  ASSERT_TRUE(c.replay.has_value());
  EXPECT_TRUE(c.replay->constraints_held);
  const Verdict v = verify_certificate(to_json(c), VerifyOptions{});
  EXPECT_TRUE(v.valid);
}

TEST(Bundled, PaperProblemAsPrintedIsProvenInfeasible) {
  const Problem p = load_problem_file(path("problems/aerospace2023.json"));
  EXPECT_EQ(p.lmi.layout, LmiLayout::AsPrinted);
  const Lmi lmi = build_lmi(p.lmi);
  const SolveResult r = solve_lmi(lmi, p.lmi.objective);
  ASSERT_EQ(r.status, SolveStatus::Infeasible);
  EXPECT_NEAR(r.t, reference_tstar("paper_eps_fixed_1_n4_as-printed"), 1e-6);
  const Verdict v = verify_certificate(to_json(make_certificate(p, lmi, p.lmi.objective, r)), VerifyOptions{});
  EXPECT_TRUE(v.valid);
  // The published gains replayed on the printed scenario stop at t = 0: Assumption 1.
  const ClosedLoopSpec spec = make_closed_loop_spec(p, p.gains->L1, p.gains->L2, 1.0, 1.0);
  const SimulationSummary s = simulate(spec, SimulationSettings{});
  ASSERT_TRUE(s.failure.has_value());
  EXPECT_EQ(s.failure->channel, "h");
  EXPECT_EQ(s.failure->time, 0.0);
}

TEST(Bundled, PublishedGainsHoldUnderTheBarrierLawAndNotUnderTheQuadraticOne) {
  const Problem p = load_problem_file(path("problems/paper-gains-replay.json"));
  const ClosedLoopSpec spec = make_closed_loop_spec(p, p.gains->L1, p.gains->L2, 1.0, 1.0);
  SimulationSettings blf;
  blf.law = Law::Blf;
  EXPECT_TRUE(simulate(spec, blf).constraints_held);
  SimulationSettings quadratic;
  quadratic.law = Law::Quadratic;
  const SimulationSummary q = simulate(spec, quadratic);
  EXPECT_FALSE(q.constraints_held);
  EXPECT_GT(q.max_e1_ratio.maxCoeff(), 1.0);
}

// problems/certified.json, the whole chain: M2 from the airframe over the rate box, LMI (31)
// feasible with it (cvxopt, scripts/reference_lmi.py solve --M1 0 --M2 0.03251147218453
// --free 3,4,5,6: t* = -0.8992469935), and a replay that stays inside the box and every bound,
// where the Lipschitz-type bound therefore holds along the run.
TEST(Bundled, CertifiedProblemHoldsTheWholeChain) {
  const Problem p = load_problem_file(path("problems/certified.json"));
  ASSERT_TRUE(p.lmi.rate_box.has_value());
  EXPECT_EQ(p.lmi.M1, 0.0);
  EXPECT_NEAR(p.lmi.M2, 0.03251147218453, 1e-13);
  const Lmi lmi = build_lmi(p.lmi);
  const SolveResult r = solve_lmi(lmi, p.lmi.objective);
  ASSERT_EQ(r.status, SolveStatus::Feasible) << r.info.message;
  EXPECT_NEAR(r.t, -0.8992469935, 1e-6);
  const Certificate c = make_certificate(p, lmi, p.lmi.objective, r);
  ASSERT_TRUE(c.replay.has_value());
  EXPECT_TRUE(c.replay->constraints_held);
  EXPECT_LE(c.replay->max_rate_ratio.maxCoeff(), 0.8);
  EXPECT_LE(c.replay->max_lipschitz_ratio, 1.0);
  const Verdict v = verify_certificate(to_json(c), VerifyOptions{});
  EXPECT_TRUE(v.valid);
}

// The library call behind synth: its certificate's replay is what replay() gives again, and an
// infeasible certificate has nothing to replay.
TEST(Bundled, SynthesiseAndReplayAreTheLibraryPipeline) {
  const Problem p = load_problem_file(path("problems/certified.json"));
  const Synthesis s = synthesise(p);
  ASSERT_EQ(s.result.status, SolveStatus::Feasible);
  ASSERT_TRUE(s.certificate.replay.has_value());
  const SimulationSummary again = replay(p, s.certificate);
  EXPECT_EQ(again.max_e1_ratio, s.certificate.replay->max_e1_ratio);
  EXPECT_EQ(again.max_e2_ratio, s.certificate.replay->max_e2_ratio);
  EXPECT_EQ(again.integration.steps, s.certificate.replay->integration.steps);
  SynthesisOptions no_replay;
  no_replay.replay = false;
  EXPECT_FALSE(synthesise(p, no_replay).certificate.replay.has_value());

  const Problem paper = load_problem_file(path("problems/aerospace2023.json"));
  const Synthesis infeasible = synthesise(paper);
  ASSERT_EQ(infeasible.result.status, SolveStatus::Infeasible);
  EXPECT_THROW(replay(paper, infeasible.certificate), InputError);
}
