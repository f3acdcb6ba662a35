// One closed-loop replay in-process, as a clearance campaign runs it (issue 16, item 5): the
// published gains of problems/paper-gains-replay.json over the paper's 20 s scenario, samples
// every 1 ms, default integrator (dopri5, rtol 1e-8, atol 1e-10), every sample and step
// checked. `_samples` adds a sample callback, as simulate --csv has. Uses the public API only,
// so the same file builds against older trees for before/after comparisons.
#include <benchmark/benchmark.h>

#include <functional>
#include <string>

#include "helisynth/closed_loop.hpp"
#include "helisynth/problem.hpp"

namespace {

helisynth::ClosedLoopSpec paper_replay_spec() {
  const helisynth::Problem p = helisynth::load_problem_file(
      std::string(HELISYNTH_SOURCE_DIR) + "/problems/paper-gains-replay.json");
  helisynth::ClosedLoopSpec spec =
      helisynth::make_closed_loop_spec(p, p.gains->L1, p.gains->L2, p.lmi.epsilon[0].value,
                                       p.lmi.epsilon[1].value);
  spec.scenario.step = 1e-3;
  return spec;
}

void replay(benchmark::State& state, bool with_samples) {
  const helisynth::ClosedLoopSpec spec = paper_replay_spec();
  const helisynth::SimulationSettings set;
  double sum = 0.0;
  const std::function<void(const helisynth::Sample&)> sink = [&sum](const helisynth::Sample& s) { sum += s.Tm; };
  for (auto _ : state) {
    const helisynth::SimulationSummary s = with_samples ? helisynth::simulate(spec, set, sink)
                                                        : helisynth::simulate(spec, set);
    benchmark::DoNotOptimize(s.max_e1_ratio.data());
    benchmark::DoNotOptimize(sum);
    if (!s.constraints_held || s.t_end != spec.scenario.horizon) {
      state.SkipWithError("the replay did not hold over the horizon");
      break;
    }
    state.counters["steps"] = static_cast<double>(s.integration.steps);
    state.counters["samples"] = static_cast<double>(s.samples);
  }
}

}  // namespace

BENCHMARK_CAPTURE(replay, paper_20s_1ms, false)->Unit(benchmark::kMillisecond)->Repetitions(15);
BENCHMARK_CAPTURE(replay, paper_20s_1ms_samples, true)->Unit(benchmark::kMillisecond)->Repetitions(5);

BENCHMARK_MAIN();
