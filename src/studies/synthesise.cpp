// synthesise(): the pipeline of helisynth synth as a library call.
#include "helisynth/synthesise.hpp"

#include "helisynth/error.hpp"

namespace helisynth {

namespace {

Synthesis synthesise_from(const Problem& problem, const SynthesisOptions& options, const WarmStart* start) {
  const Objective objective = options.objective.value_or(problem.lmi.objective);
  Lmi lmi = build_lmi(problem.lmi);
  SolveResult result =
      start ? solve_lmi(lmi, objective, options.solver, *start) : solve_lmi(lmi, objective, options.solver);
  Certificate certificate =
      make_certificate(problem, lmi, objective, result, options.replay, options.replay_settings);
  return {std::move(lmi), std::move(result), std::move(certificate)};
}

}  // namespace

Synthesis synthesise(const Problem& problem, const SynthesisOptions& options) {
  return synthesise_from(problem, options, nullptr);
}

Synthesis synthesise(const Problem& problem, const SynthesisOptions& options, const WarmStart& start) {
  return synthesise_from(problem, options, &start);
}

SimulationSummary replay(const Problem& problem, const Certificate& certificate,
                         const SimulationSettings& settings) {
  if (certificate.status != SolveStatus::Feasible) {
    throw InputError("/gains", "the certificate carries no gains (not a feasible result); there is nothing to replay");
  }
  const ClosedLoopSpec spec =
      make_closed_loop_spec(problem, certificate.gains.L1, certificate.gains.L2,
                            certificate.decision.epsilon[0], certificate.decision.epsilon[1]);
  SimulationSettings s = settings;
  if (problem.controller) s.law = problem.controller->law;
  return simulate(spec, s);
}

}  // namespace helisynth
