// tune (tune.hpp): the cost against an independent quadrature, rejection of infeasible and
// failing points, a case whose optimum is known from a dense grid, and determinism.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <sys/wait.h>

#include "helisynth/closed_loop.hpp"
#include "helisynth/error.hpp"
#include "helisynth/lipschitz.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/problem_edit.hpp"
#include "helisynth/synthesise.hpp"
#include "helisynth/tune.hpp"

using namespace helisynth;
using nlohmann::json;

namespace {

std::string path(const std::string& rel) { return std::string(HELISYNTH_SOURCE_DIR) + "/" + rel; }

json certified() { return load_problem_file(path("problems/certified.json")).document; }

// The ISE cost by a second route: Simpson's rule on the replay's samples (an even number of
// equal intervals), with the gains from synthesise() and the problem's law.
double ise_by_simpson(const json& doc) {
  const Problem p = problem_from_json(doc);
  SynthesisOptions options;
  options.replay = false;
  const Certificate c = synthesise(p, options).certificate;
  EXPECT_EQ(c.status, SolveStatus::Feasible);
  const ClosedLoopSpec spec =
      make_closed_loop_spec(p, c.gains.L1, c.gains.L2, c.decision.epsilon[0], c.decision.epsilon[1]);
  SimulationSettings s;
  s.law = p.controller->law;
  std::vector<double> f;
  double h = 0.0;
  double last = 0.0;
  const SimulationSummary summary = simulate(spec, s, [&](const Sample& smp) {
    double v = 0.0;
    for (int i = 0; i < 4; ++i) v += (smp.e1(i) / p.controller->kb1(i)) * (smp.e1(i) / p.controller->kb1(i));
    if (!f.empty()) h = smp.t - last;
    last = smp.t;
    f.push_back(v);
  });
  EXPECT_FALSE(summary.failure.has_value());
  EXPECT_EQ(f.size() % 2, 1u);  // 20 s at 1e-3: 20000 intervals
  double sum = f.front() + f.back();
  for (std::size_t i = 1; i + 1 < f.size(); ++i) sum += (i % 2 ? 4 : 2) * f[i];
  return sum * h / 3;
}

}  // namespace

TEST(Tune, IseMatchesSimpsonOnTheSamples) {
  const std::vector<TuneParam> params{{"controller.k1", 0.5, 4}};
  const TuneEvaluation e = evaluate_tune_point(certified(), params, {2.0}, TuneSettings{});
  ASSERT_TRUE(e.accepted) << e.reason;
  EXPECT_NEAR(e.cost, ise_by_simpson(certified()), 1e-5 * e.cost);
  EXPECT_EQ(e.objective, e.cost);
}

// Peak, effort and settling from the samples, computed here: the summary's peak and effort are
// maxima over every integrator step, so the sampled ones may only be smaller (by little, at a
// 1 ms sample spacing); settling is the first sample after the last one outside the band.
TEST(Tune, PeakEffortAndSettlingAgreeWithTheSamples) {
  const json doc = certified();
  const Problem p = problem_from_json(doc);
  SynthesisOptions options;
  options.replay = false;
  const Certificate c = synthesise(p, options).certificate;
  const ClosedLoopSpec spec =
      make_closed_loop_spec(p, c.gains.L1, c.gains.L2, c.decision.epsilon[0], c.decision.epsilon[1]);
  SimulationSettings sim;
  double peak = 0.0, effort = 0.0, settled = 0.0;
  bool inside = true;
  const double band = TuneSettings{}.settling_band;
  simulate(spec, sim, [&](const Sample& smp) {
    const double ratio = smp.e1.cwiseAbs().cwiseQuotient(p.controller->kb1).maxCoeff();
    peak = std::max(peak, ratio);
    effort = std::max(effort, smp.u.cwiseAbs().maxCoeff());
    if (ratio > band) {
      inside = false;
    } else if (!inside) {
      inside = true;
      settled = smp.t;
    }
  });
  ASSERT_TRUE(inside);  // this run settles before the horizon
  const std::vector<TuneParam> params{{"controller.k1", 0.5, 4}};
  TuneSettings s;
  s.cost = TuneCost::Peak;
  const double peak_cost = evaluate_tune_point(doc, params, {2.0}, s).cost;
  EXPECT_GE(peak_cost, peak);
  EXPECT_LE(peak_cost, peak * (1 + 1e-3));
  s.cost = TuneCost::Effort;
  const double effort_cost = evaluate_tune_point(doc, params, {2.0}, s).cost;
  EXPECT_GE(effort_cost, effort);
  EXPECT_LE(effort_cost, effort * (1 + 1e-3));
  s.cost = TuneCost::Settling;
  EXPECT_EQ(evaluate_tune_point(doc, params, {2.0}, s).cost, settled);
  EXPECT_GT(settled, 0.0);
}

TEST(Tune, RejectsAnInfeasibleLmiAndAFailedReplay) {
  const json doc = certified();
  const Problem p = problem_from_json(doc);
  // A uniform box of 1.1 rad/s gives M2 >= 1/4, for which no eps makes (31) feasible
  // (README; scripts/reference_lmi.py).
  ASSERT_GE(lipschitz_M2(p.airframe, Eigen::Vector3d::Constant(1.1)).M2, 0.25);
  const double bound = tune_cost_bound(TuneCost::Ise, *p.scenario);
  const TuneEvaluation lmi = evaluate_tune_point(doc, {{"lmi.lipschitz.rates", 0.3, 1.5}}, {1.1}, TuneSettings{});
  EXPECT_FALSE(lmi.accepted);
  EXPECT_NE(lmi.reason.find("LMI (31) infeasible"), std::string::npos) << lmi.reason;
  EXPECT_GE(lmi.objective, 2 * bound);
  // h(0) = 5.5 and hd = 6: |e1_h(0)| = 0.5 >= kb1_h = 0.4 breaks Assumption 1 at t = 0.
  const TuneEvaluation replay = evaluate_tune_point(doc, {{"controller.kb1.0", 0.3, 1}}, {0.4}, TuneSettings{});
  EXPECT_FALSE(replay.accepted);
  EXPECT_NE(replay.reason.find("assumption at t = 0"), std::string::npos) << replay.reason;
  EXPECT_GE(replay.objective, bound);
  EXPECT_LE(replay.objective, 2 * bound);
}

// On [1, 3] the ISE falls with k1 at every point of a dense grid (computed here with
// Simpson's rule), so the best point of the box is k1 = 3; tune must get there from k1 = 2.
TEST(Tune, FindsTheKnownBestPointOfAMonotoneCase) {
  const json doc = certified();
  std::vector<double> grid_cost;
  for (int i = 0; i <= 8; ++i) {
    json d = doc;
    set_key(d, "controller.k1", 1.0 + 0.25 * i);
    grid_cost.push_back(ise_by_simpson(d));
    if (i > 0) {
      ASSERT_LT(grid_cost[i], grid_cost[i - 1]) << "not monotone at k1 = " << 1.0 + 0.25 * i;
    }
  }
  TuneSettings settings;
  settings.max_evals = 20;
  const TuneResult r = tune(doc, {{"controller.k1", 1, 3}}, settings);
  ASSERT_TRUE(r.found);
  ASSERT_TRUE(r.start_evaluation.accepted);
  EXPECT_EQ(r.start, std::vector<double>{2.0});
  EXPECT_NEAR(r.x[0], 3.0, 1e-3);
  EXPECT_LE(r.cost, grid_cost.back() * (1 + 1e-5));
  EXPECT_LT(r.cost, r.start_evaluation.cost);
  // The tuned problem carries the point, its certificate the replay that held.
  EXPECT_EQ(r.tuned["controller"]["k1"].get<double>(), r.x[0]);
  EXPECT_EQ(r.certificate.status, SolveStatus::Feasible);
  ASSERT_TRUE(r.certificate.replay.has_value());
  EXPECT_TRUE(r.certificate.replay->constraints_held);
}

TEST(Tune, SameInputsSameTrace) {
  TuneSettings settings;
  settings.max_evals = 10;
  settings.algorithm = TuneAlgorithm::Bobyqa;
  const std::vector<TuneParam> params{{"controller.k1", 0.5, 4}, {"controller.k2", 0.5, 4}};
  const TuneResult a = tune(certified(), params, settings);
  const TuneResult b = tune(certified(), params, settings);
  ASSERT_EQ(a.trace.size(), b.trace.size());
  for (std::size_t i = 0; i < a.trace.size(); ++i) {
    EXPECT_EQ(a.trace[i].x, b.trace[i].x) << i;
    EXPECT_EQ(a.trace[i].objective, b.trace[i].objective) << i;
  }
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.cost, b.cost);
}

TEST(Tune, NeverReturnsARejectedPoint) {
  TuneSettings settings;
  settings.max_evals = 12;
  const TuneResult r = tune(certified(), {{"lmi.lipschitz.rates", 0.3, 1.2}}, settings);
  ASSERT_TRUE(r.found);
  int rejected = 0;
  for (const TuneEvaluation& e : r.trace) {
    if (!e.accepted) {
      ++rejected;
    } else {
      EXPECT_GE(e.cost, r.cost);
    }
  }
  EXPECT_GT(rejected, 0);
  const TuneEvaluation again = evaluate_tune_point(certified(), {{"lmi.lipschitz.rates", 0.3, 1.2}}, r.x, settings);
  EXPECT_TRUE(again.accepted) << again.reason;
  EXPECT_EQ(again.cost, r.cost);
}

TEST(Tune, NoAcceptedPointInAProvablyInfeasibleBox) {
  const Problem p = problem_from_json(certified());
  ASSERT_GE(lipschitz_M2(p.airframe, Eigen::Vector3d::Constant(1.05)).M2, 0.25);  // M2 grows with the box
  TuneSettings settings;
  settings.max_evals = 5;
  const TuneResult r = tune(certified(), {{"lmi.lipschitz.rates", 1.05, 1.5}}, settings);
  EXPECT_FALSE(r.found);
  for (const TuneEvaluation& e : r.trace) EXPECT_FALSE(e.accepted);
}

TEST(Tune, BadInputIsAnInputError) {
  EXPECT_THROW(tune(certified(), {{"controller.k9", 1, 2}}), InputError);
  EXPECT_THROW(tune(certified(), {{"controller.k1", 2, 1}}), InputError);
  EXPECT_THROW(tune(certified(), {{"controller.k1", 0, 1}}), InputError);  // k1 = 0 is refused
  TuneSettings s;
  s.start = {5.0};
  EXPECT_THROW(tune(certified(), {{"controller.k1", 1, 2}}, s), InputError);
  json observer_only = load_problem_file(path("tests/data/good/observer_only_n8.json")).document;
  EXPECT_THROW(tune(observer_only, {{"lmi.M2", 0.01, 0.1}}), InputError);
}

// NLopt's C++ wrapper turns a callback's exception into a generic failure; tune must hand the
// original back (an InputError is exit 2, not a silently shortened search).
TEST(Tune, AnExceptionDuringTheSearchReachesTheCaller) {
  int calls = 0;
  const auto throw_on_second = [&calls](const TuneEvaluation&, double) {
    if (++calls == 2) throw InputError("/controller/k1", "stop here");
  };
  try {
    tune(certified(), {{"controller.k1", 1, 3}}, TuneSettings{}, throw_on_second);
    FAIL() << "expected the InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path(), "/controller/k1");
    EXPECT_EQ(calls, 2);
  }
}

TEST(TuneCli, WritesTheTunedProblemAndAVerifiableCertificate) {
  const std::string dir = testing::TempDir();
  const std::string out = dir + "tune_cli.json";
  const std::string cert = dir + "tune_cli.cert.json";
  std::remove(out.c_str());
  std::remove(cert.c_str());
  const std::string bin = HELISYNTH_BINARY;
  const std::string problem = path("problems/certified.json");
  const std::string cmd = bin + " tune " + problem + " --params controller.k1 --bounds 1:3 --max-evals 8 -q --json -o " +
                          out + " > " + dir + "tune_cli.stdout";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const json summary = read_json_file(dir + "tune_cli.stdout");
  const json tuned = read_json_file(out);
  EXPECT_EQ(tuned["controller"]["k1"].get<double>(), summary["values"]["controller.k1"].get<double>());
  EXPECT_LT(summary["cost"].get<double>(), summary["start_cost"].get<double>());
  EXPECT_EQ(std::system((bin + " verify -q " + cert).c_str()), 0);

  // No accepted point: exit 1 and nothing written.
  const std::string none = dir + "tune_cli_none.json";
  std::remove(none.c_str());
  const int status = std::system((bin + " tune " + problem + " --params lmi.lipschitz.rates --bounds 1.05:1.5 --max-evals 3 -q -o " +
                                  none + " 2> /dev/null").c_str());
  EXPECT_EQ(WEXITSTATUS(status), 1);
  EXPECT_EQ(std::fopen(none.c_str(), "r"), nullptr);
  const int bad = std::system((bin + " tune " + problem + " --params controller.k1 --bounds 1 -o " + none + " 2> /dev/null").c_str());
  EXPECT_EQ(WEXITSTATUS(bad), 2);
}
