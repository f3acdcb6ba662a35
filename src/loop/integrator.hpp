#pragma once
// Internal: the integrators of a closed-loop run. Each drives the system (ClosedLoop::eval),
// hands every accepted step and every sample to the Monitor, and reports what it did in
// summary.integration. A new integrator is one function here.
#include <functional>

#include "loop/monitor.hpp"

namespace helisynth::loop {

using SampleSink = std::function<void(double t, const LoopState& s, const Eval& ev)>;

/// Boost.Odeint's Dormand-Prince 5(4) with dense output.
void run_dopri5(const ClosedLoop& loop, const SimulationSettings& settings, Monitor& monitor,
                SimulationSummary& summary, const SampleSink& on_sample);

/// Boost.Odeint's classical RK4 at a fixed step, each step checked by step doubling.
void run_rk4(const ClosedLoop& loop, const SimulationSettings& settings, Monitor& monitor,
             SimulationSummary& summary, const SampleSink& on_sample);

}  // namespace helisynth::loop
