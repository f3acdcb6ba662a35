#pragma once
// Internal: the integrators of a closed-loop run. Each drives the system (ClosedLoop::eval),
// hands every accepted step and every sample to the Monitor, and reports what it did in
// summary.integration. A new integrator is one function here.
#include <array>
#include <functional>
#include <vector>

#include "loop/monitor.hpp"

namespace helisynth::loop {

using SampleSink = std::function<void(double t, const LoopState& s, const Eval& ev)>;

}  // namespace helisynth::loop

namespace helisynth {

struct SampleReference {
  std::array<ReferenceChannel, 4> reference;
  double step = 0.0, horizon = 0.0;
  Arithmetic arithmetic = Arithmetic::Portable;  // a replay in another arithmetic ignores the table
  std::vector<ReferenceSample> at;  // at sample k, k = 0, 1, ... (the last at the horizon)
  /// Made for this scenario: the same reference, step and horizon, compared exactly.
  bool matches(const Scenario& scenario) const;
};

}  // namespace helisynth

namespace helisynth::loop {

/// Boost.Odeint's Dormand-Prince 5(4) with dense output.
void run_dopri5(const ClosedLoop& loop, const SimulationSettings& settings, Monitor& monitor,
                SimulationSummary& summary, const SampleSink& on_sample);

/// Boost.Odeint's classical RK4 at a fixed step, each step checked by step doubling.
void run_rk4(const ClosedLoop& loop, const SimulationSettings& settings, Monitor& monitor,
             SimulationSummary& summary, const SampleSink& on_sample);

}  // namespace helisynth::loop
