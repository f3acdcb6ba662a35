// Sweep throughput (issue 7): points per second (items_per_second) of run_sweep over a grid of
// lmi.M2 on the paper's data, synth only and with --replay, at -j 1 and -j 2 (worker
// processes), and the same over the rate box of problems/certified.json, where the points are
// feasible and the replays really run (the paper's data is infeasible at every M2 with eps = 1,
// so its "with replay" sweep replays nothing). Report medians:
//   build/bench/bench_sweep --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <sys/resource.h>

#include <benchmark/benchmark.h>

#include "helisynth/problem.hpp"
#include "helisynth/sweep.hpp"

namespace {

using namespace helisynth;

constexpr std::size_t kPoints = 32;

// CPU seconds of this process and of its waited-for children (the sweep's workers).
double cpu_seconds() {
  double total = 0.0;
  for (const int who : {RUSAGE_SELF, RUSAGE_CHILDREN}) {
    rusage u{};
    getrusage(who, &u);
    total += static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
             1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
  }
  return total;
}

void run(benchmark::State& state, const std::string& problem, const std::string& vary) {
  const nlohmann::json base = read_json_file(std::string(HELISYNTH_SOURCE_DIR) + "/problems/" + problem);
  SweepOptions options;
  options.jobs = static_cast<unsigned>(state.range(0));
  options.synthesis.replay = state.range(1) != 0;
  const SweepPlan plan(base, Grid({parse_vary(vary)}, false), options);
  const std::vector<std::size_t> indices = plan.indices();
  std::size_t feasible = 0, replays = 0;
  const double cpu0 = cpu_seconds();
  for (auto _ : state) {
    feasible = replays = 0;
    run_sweep(plan, indices, [&](const nlohmann::json& r) {
      feasible += r["status"] == "feasible";
      replays += r.contains("replay") && !r["replay"].is_null();
    });
  }
  const double points = static_cast<double>(state.iterations() * indices.size());
  state.SetItemsProcessed(static_cast<int64_t>(points));
  // Workers included: what a point costs in CPU whatever the other load on the machine.
  state.counters["cpu_ms_per_point"] = 1e3 * (cpu_seconds() - cpu0) / points;
  state.counters["feasible"] = static_cast<double>(feasible);
  state.counters["replayed"] = static_cast<double>(replays);
}

// args: jobs, replay
void BM_SweepPaperM2(benchmark::State& state) {
  run(state, "aerospace2023.json", "lmi.M2=0.01:0.5:" + std::to_string(kPoints));
}
BENCHMARK(BM_SweepPaperM2)->ArgsProduct({{1, 2}, {0, 1}})->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SweepCertifiedRates(benchmark::State& state) {
  run(state, "certified.json", "lmi.lipschitz.rates=0.3:0.45:" + std::to_string(kPoints));
}
BENCHMARK(BM_SweepCertifiedRates)->ArgsProduct({{1, 2}, {0, 1}})->Unit(benchmark::kMillisecond)->UseRealTime();

// What a point costs before the solve: substitution and the loader (schema + semantic checks).
void BM_PointLoad(benchmark::State& state) {
  const nlohmann::json base = read_json_file(std::string(HELISYNTH_SOURCE_DIR) + "/problems/aerospace2023.json");
  const SweepPlan plan(base, Grid({parse_vary("lmi.M2=0.01:0.5:32")}, false), {});
  std::size_t i = 0;
  for (auto _ : state) {
    Problem p = problem_from_json(plan.point_document(i++ % 32));
    benchmark::DoNotOptimize(p.lmi.M2);
  }
}
BENCHMARK(BM_PointLoad)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
