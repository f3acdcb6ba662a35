// The penalised closed-loop cost of a tuning point (tune.hpp); the optimiser is nlopt_tune.cpp.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "formats/format.hpp"
#include "helisynth/error.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/problem_edit.hpp"
#include "helisynth/synthesise.hpp"
#include "helisynth/tune.hpp"

namespace helisynth {
namespace {

using nlohmann::json;

// The cost of one replay, accumulated from the samples t = 0, step, ..., horizon.
struct CostAccumulator {
  Eigen::Vector4d kb1;
  double band = 0.0;
  double ise = 0.0;
  double last_t = 0.0;
  double last_integrand = 0.0;
  bool first = true;
  double settled_since = 0.0;  // first sample time after the last sample outside the band

  void add(const Sample& s) {
    const Eigen::Vector4d ratio = s.e1.cwiseAbs().cwiseQuotient(kb1);
    const double integrand = ratio.squaredNorm();
    if (!first) ise += 0.5 * (s.t - last_t) * (integrand + last_integrand);  // trapezoid rule
    if (ratio.maxCoeff() > band) settled_since = std::numeric_limits<double>::quiet_NaN();
    else if (std::isnan(settled_since)) settled_since = s.t;
    first = false;
    last_t = s.t;
    last_integrand = integrand;
  }
};

TuneEvaluation reject(std::vector<double> x, double penalty, std::string reason) {
  TuneEvaluation e;
  e.x = std::move(x);
  e.objective = penalty;
  e.reason = std::move(reason);
  return e;
}

}  // namespace

void TuneSettings::validate(std::size_t parameters) const {
  if (max_evals < 1) throw InputError("", "--max-evals must be at least 1, got " + std::to_string(max_evals));
  if (!(xtol_rel > 0) || !std::isfinite(xtol_rel)) throw InputError("", "--xtol must be > 0, got " + detail::num6(xtol_rel));
  if (!(initial_step > 0 && initial_step <= 1)) {
    throw InputError("", "initial step must be in (0, 1] of each range, got " + detail::num6(initial_step));
  }
  if (!(settling_band > 0 && settling_band < 1)) {
    throw InputError("", "--settling-band must be in (0, 1) (a fraction of kb1), got " + detail::num6(settling_band));
  }
  if (!(simulation.rtol > 0) || !(simulation.atol > 0) || !std::isfinite(simulation.rtol) ||
      !std::isfinite(simulation.atol)) {
    throw InputError("", "--rtol and --atol must be finite and > 0, got " + detail::num6(simulation.rtol) + " and " +
                             detail::num6(simulation.atol));
  }
  if (!start.empty() && start.size() != parameters) {
    throw InputError("", "--start has " + std::to_string(start.size()) + " values for " + std::to_string(parameters) +
                             " parameters");
  }
}

double tune_cost_bound(TuneCost cost, const Scenario& scenario) {
  switch (cost) {
    case TuneCost::Ise: return 4.0 * scenario.horizon;
    case TuneCost::Peak: return 1.0;
    case TuneCost::Settling: return scenario.horizon;
    case TuneCost::Effort: return 1e6;
  }
  return 1e6;
}

json tuned_problem(const json& doc, const std::vector<TuneParam>& params, const std::vector<double>& x) {
  json edited = doc;
  for (std::size_t i = 0; i < params.size(); ++i) set_key(edited, params[i].key, x[i]);
  return edited;
}

TuneEvaluation evaluate_tune_point(const json& doc, const std::vector<TuneParam>& params,
                                   const std::vector<double>& x, const TuneSettings& settings) {
  // The bound comes from the unedited scenario: the tuned keys are not expected to move the
  // horizon, and if one does the penalty levels still order rejections the same way.
  const Problem base = problem_from_json(doc);
  if (!base.controller) throw InputError("/controller", "tune needs a problem with a controller and a scenario");
  if (!base.scenario) throw InputError("/scenario", "tune needs a problem with a controller and a scenario");
  const double B = tune_cost_bound(settings.cost, *base.scenario);

  Problem problem;
  try {
    problem = problem_from_json(tuned_problem(doc, params, x));
  } catch (const InputError& e) {
    return reject(x, 3 * B, std::string("invalid problem: ") + e.what());
  }
  SynthesisOptions options;
  options.solver = settings.solver;
  options.replay = false;  // replayed below, with the samples the cost needs
  const Synthesis synthesis = synthesise(problem, options);
  const Certificate& cert = synthesis.certificate;
  if (cert.status != SolveStatus::Feasible) {
    const double t = synthesis.result.t;
    return reject(x, B * (2 + std::max(0.0, t) / (1 + std::abs(t))),
                  std::string("LMI (31) ") + to_string(cert.status) + ", t* = " + detail::num6(t));
  }
  const ClosedLoopSpec spec = make_closed_loop_spec(problem, cert.gains.L1, cert.gains.L2,
                                                    cert.decision.epsilon[0], cert.decision.epsilon[1]);
  SimulationSettings sim = settings.simulation;
  sim.law = problem.controller->law;
  CostAccumulator acc;
  acc.kb1 = problem.controller->kb1;
  acc.band = settings.settling_band;
  const SimulationSummary summary = simulate(spec, sim, [&acc](const Sample& s) { acc.add(s); });
  if (summary.failure) {
    const Failure& f = *summary.failure;
    const double horizon = problem.scenario->horizon;
    const double elapsed = horizon > 0 ? std::clamp(1 - f.time / horizon, 0.0, 1.0) : 1.0;
    return reject(x, B * (1 + elapsed),
                  std::string("replay: ") + to_string(f.kind) + " at t = " + detail::num6(f.time) +
                      (f.channel.empty() ? "" : " (" + f.channel + ")") + ": " + f.reason);
  }
  TuneEvaluation e;
  e.x = x;
  e.accepted = true;
  switch (settings.cost) {
    case TuneCost::Ise: e.cost = acc.ise; break;
    case TuneCost::Peak: e.cost = summary.max_e1_ratio.maxCoeff(); break;
    case TuneCost::Effort: e.cost = summary.max_abs_u.maxCoeff(); break;
    case TuneCost::Settling:
      e.cost = std::isnan(acc.settled_since) ? problem.scenario->horizon : acc.settled_since;
      break;
  }
  e.objective = e.cost;
  return e;
}

}  // namespace helisynth
