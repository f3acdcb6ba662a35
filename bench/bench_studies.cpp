// Benchmarks of the parameter studies: one frontier of the certified rate box, its
// probes on either side of the frontier (an infeasible probe also builds the dual
// certificate inside synthesise()), and one tuning evaluation (synthesis + replay + cost).
// Report medians: --benchmark_repetitions=N --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "helisynth/frontier.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/synthesise.hpp"
#include "helisynth/tune.hpp"

namespace {

using namespace helisynth;

nlohmann::json certified() {
  return load_problem_file(std::string(HELISYNTH_SOURCE_DIR) + "/problems/certified.json").document;
}

void BM_FrontierCertifiedRates(benchmark::State& state) {
  const nlohmann::json doc = certified();
  int solves = 0;
  for (auto _ : state) {
    const FrontierResult r = find_frontier(doc, {"lmi.lipschitz.rates"});
    solves = r.solves;
    benchmark::DoNotOptimize(r.scale_lo);
  }
  state.counters["solves"] = solves;
}
BENCHMARK(BM_FrontierCertifiedRates)->Unit(benchmark::kMillisecond);

// One probe of the frontier at s = range / 4: 4 (s = 1, feasible) or 8 (s = 2, infeasible).
void BM_FrontierProbe(benchmark::State& state) {
  const Problem p =
      problem_from_json(scaled_problem(certified(), {"lmi.lipschitz.rates"}, static_cast<double>(state.range(0)) / 4));
  SynthesisOptions options;
  options.objective = Objective::Feasibility;
  options.replay = false;
  for (auto _ : state) {
    const Synthesis s = synthesise(p, options);
    benchmark::DoNotOptimize(s.result.t);
  }
}
BENCHMARK(BM_FrontierProbe)->Arg(4)->Arg(8)->Unit(benchmark::kMillisecond);

void BM_TuneEvaluation(benchmark::State& state) {
  const nlohmann::json doc = certified();
  const std::vector<TuneParam> params{{"controller.k1", 0.5, 4}};
  for (auto _ : state) {
    const TuneEvaluation e = evaluate_tune_point(doc, params, {2.0}, TuneSettings{});
    benchmark::DoNotOptimize(e.objective);
  }
}
BENCHMARK(BM_TuneEvaluation)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
