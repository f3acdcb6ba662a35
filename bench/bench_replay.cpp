// One closed-loop replay in-process, as a clearance campaign runs it (issue 16, item 5): the
// published gains of problems/paper-gains-replay.json over the paper's 20 s scenario, samples
// every 1 ms, default integrator (dopri5, rtol 1e-8, atol 1e-10), every sample and step
// checked. `_samples` adds a sample callback, as simulate --csv has. Uses the public API only,
// so the same file builds against older trees for before/after comparisons (without
// `arithmetic_ab`, which needs SimulationSettings::arithmetic).
//
// arithmetic_ab: the libm arithmetic (glibc's sin, cos, pow: what every replay used before
// integration.arithmetic) against the portable one, one replay of each in turn, so that the VM's
// drift (20 % within minutes here) falls on both alike; counters: the medians and minima of each
// and the median of the per-pair ratios libm / portable.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <functional>
#include <string>
#include <vector>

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

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

void arithmetic_ab(benchmark::State& state) {
  const helisynth::ClosedLoopSpec spec = paper_replay_spec();
  helisynth::SimulationSettings portable, libm;
  libm.arithmetic = helisynth::Arithmetic::Libm;
  std::vector<double> t_libm, t_portable, ratio;
  const auto timed = [&spec](const helisynth::SimulationSettings& set) {
    const auto start = std::chrono::steady_clock::now();
    const helisynth::SimulationSummary s = helisynth::simulate(spec, set);
    benchmark::DoNotOptimize(s.max_e1_ratio.data());
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  };
  for (auto _ : state) {
    const double a = timed(libm), b = timed(portable);
    t_libm.push_back(a);
    t_portable.push_back(b);
    ratio.push_back(a / b);
  }
  state.counters["libm_median_ms"] = median(t_libm);
  state.counters["portable_median_ms"] = median(t_portable);
  state.counters["libm_min_ms"] = *std::min_element(t_libm.begin(), t_libm.end());
  state.counters["portable_min_ms"] = *std::min_element(t_portable.begin(), t_portable.end());
  state.counters["median_ratio"] = median(ratio);
}

}  // namespace

BENCHMARK(arithmetic_ab)->Unit(benchmark::kMillisecond)->Iterations(60);
BENCHMARK_CAPTURE(replay, paper_20s_1ms, false)->Unit(benchmark::kMillisecond)->Repetitions(15);
BENCHMARK_CAPTURE(replay, paper_20s_1ms_samples, true)->Unit(benchmark::kMillisecond)->Repetitions(5);

BENCHMARK_MAIN();
