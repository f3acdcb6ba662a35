#pragma once
// Synthesis as one library call: problem -> LMI (31) -> solve -> certificate (with the replay
// of the closed loop when the problem has one). synth, and the batch studies built on it,
// call this rather than repeating the pipeline.
#include <optional>

#include "helisynth/certificate.hpp"
#include "helisynth/closed_loop.hpp"
#include "helisynth/lmi.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/solve.hpp"

namespace helisynth {

struct SynthesisOptions {
  std::optional<Objective> objective;  // unset: the problem's lmi.objective
  SolverSettings solver;
  bool replay = true;                  // replay the closed loop of a feasible result
  SimulationSettings replay_settings;  // its integrator (the law is the problem's)
};

struct Synthesis {
  Lmi lmi;
  SolveResult result;
  Certificate certificate;
};

/// Never throws for solver or replay outcomes (they are in the result); InputError only for a
/// problem the closed loop cannot be built from.
Synthesis synthesise(const Problem& problem, const SynthesisOptions& options = {});
/// The same with phase 1 started from `start` (solve_lmi's WarmStart: the verdict does not
/// depend on it, t* only within the duality gap).
Synthesis synthesise(const Problem& problem, const SynthesisOptions& options, const WarmStart& start);

/// The closed loop of `problem` with the gains and eps1, eps2 of `certificate` (feasible
/// certificates only: InputError otherwise), the problem's law and the given integrator.
SimulationSummary replay(const Problem& problem, const Certificate& certificate,
                         const SimulationSettings& settings = {});

}  // namespace helisynth
