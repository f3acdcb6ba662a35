// Closed-loop replay of the paper's 20 s scenario (MODEL.md section 6) with the default
// integrator (Boost.Odeint dopri5, rtol 1e-8, dense-output samples every scenario.step), and
// the rk4 path at a step its step-doubling check accepts. Target: the default replay of the
// paper's scenario in at most 20 ms.
#include <benchmark/benchmark.h>

#include <string>

#include "helisynth/closed_loop.hpp"
#include "helisynth/problem.hpp"

namespace {

using helisynth::ClosedLoopSpec;
using helisynth::Integrator;
using helisynth::Law;
using helisynth::SimulationSettings;

ClosedLoopSpec replay_spec() {
  const helisynth::Problem p = helisynth::load_problem_file(
      std::string(HELISYNTH_SOURCE_DIR) + "/problems/paper-gains-replay.json");
  return helisynth::make_closed_loop_spec(p, p.gains->L1, p.gains->L2, p.lmi.epsilon[0].value,
                                          p.lmi.epsilon[1].value);
}

// The paper's scenario with h(0) = 5.5 and its printed 1 ms step (the samples; dopri5 chooses
// its own steps).
ClosedLoopSpec paper_spec() {
  ClosedLoopSpec spec = replay_spec();
  spec.scenario.step = 1e-3;
  spec.scenario.initial_state(0) = 5.5;
  return spec;
}

// Specs are built inside the benchmark (not at registration) so that loading the problem
// file never runs during static initialisation.
void replay(benchmark::State& state, ClosedLoopSpec (*make_spec)(), Law law,
            Integrator integrator, double rk4_step) {
  const ClosedLoopSpec spec = make_spec();
  SimulationSettings set;
  set.law = law;
  set.integrator = integrator;
  if (integrator == Integrator::Rk4) {
    set.step = rk4_step;
    set.rtol = 1e-6;
    set.atol = 1e-8;
  }
  for (auto _ : state) {
    const helisynth::SimulationSummary s = helisynth::simulate(spec, set);
    benchmark::DoNotOptimize(s.max_e1_ratio.data());
    if (!helisynth::decided(s) || s.t_end != spec.scenario.horizon) {
      state.SkipWithError("the replay stopped before the horizon");
      break;
    }
    state.counters["steps"] = static_cast<double>(s.integration.steps);
    state.counters["rejected"] = static_cast<double>(s.integration.rejected_steps);
  }
}

}  // namespace

BENCHMARK_CAPTURE(replay, paper_dopri5_blf, &paper_spec, Law::Blf, Integrator::Dopri5, 0.0)
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(9);
BENCHMARK_CAPTURE(replay, replay_file_dopri5_blf, &replay_spec, Law::Blf, Integrator::Dopri5, 0.0)
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(9);
BENCHMARK_CAPTURE(replay, paper_rk4_1e-4_blf, &paper_spec, Law::Blf, Integrator::Rk4, 1e-4)
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5);

BENCHMARK_MAIN();
