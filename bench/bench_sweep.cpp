// Sweep throughput (issue 7): points per second (items_per_second) of run_sweep over a grid of
// lmi.M2 on the paper's data, synth only and with --replay, at -j 1 and -j 2 (worker
// processes), and the same over the rate box of problems/certified.json, where the points are
// feasible and the replays really run (the paper's data is infeasible at every M2 with eps = 1,
// so its "with replay" sweep replays nothing); the warm-start schedule over block size and
// resume weight; and where a point's time goes besides the solve. Report medians:
//   build/bench/bench_sweep --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <sys/resource.h>

#include <chrono>
#include <cmath>

#include <benchmark/benchmark.h>

#include "helisynth/certificate.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/sweep.hpp"
#include "helisynth/synthesise.hpp"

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

// warm_block 1 is every point cold (the sweep before warm starts).
void run(benchmark::State& state, const std::string& problem, const std::string& vary, unsigned jobs, bool replay,
         std::size_t warm_block, double warm_mu = SweepOptions{}.warm_mu) {
  const nlohmann::json base = read_json_file(std::string(HELISYNTH_SOURCE_DIR) + "/problems/" + problem);
  SweepOptions options;
  options.jobs = jobs;
  options.synthesis.replay = replay;
  options.warm_block = warm_block;
  options.warm_mu = warm_mu;
  const SweepPlan plan(base, Grid({parse_vary(vary)}, false), options);
  const std::vector<std::size_t> indices = plan.indices();
  std::size_t feasible = 0, replays = 0, warm = 0, newton = 0;
  const double cpu0 = cpu_seconds();
  for (auto _ : state) {
    feasible = replays = warm = newton = 0;
    run_sweep(plan, indices, [&](const nlohmann::json& r) {
      feasible += r["status"] == "feasible";
      replays += r.contains("replay") && !r["replay"].is_null();
      warm += r["warm"] == true;
      newton += r["newton"].is_number() ? r["newton"].get<std::size_t>() : 0;
    });
  }
  const double points = static_cast<double>(state.iterations() * indices.size());
  state.SetItemsProcessed(static_cast<int64_t>(points));
  // Workers included: what a point costs in CPU whatever the other load on the machine.
  state.counters["cpu_ms_per_point"] = 1e3 * (cpu_seconds() - cpu0) / points;
  state.counters["feasible"] = static_cast<double>(feasible);
  state.counters["replayed"] = static_cast<double>(replays);
  state.counters["warm"] = static_cast<double>(warm);
  // Of the emitted points (an anchor solved only as a start is not counted).
  state.counters["newton_per_point"] = static_cast<double>(newton) / static_cast<double>(indices.size());
}

// args: jobs, replay, warm_block
void BM_SweepPaperM2(benchmark::State& state) {
  run(state, "aerospace2023.json", "lmi.M2=0.01:0.5:" + std::to_string(kPoints), static_cast<unsigned>(state.range(0)),
      state.range(1) != 0, static_cast<std::size_t>(state.range(2)));
}
BENCHMARK(BM_SweepPaperM2)->ArgsProduct({{1, 2}, {0, 1}, {1, 16}})->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SweepCertifiedRates(benchmark::State& state) {
  run(state, "certified.json", "lmi.lipschitz.rates=0.3:0.45:" + std::to_string(kPoints),
      static_cast<unsigned>(state.range(0)), state.range(1) != 0, static_cast<std::size_t>(state.range(2)));
}
BENCHMARK(BM_SweepCertifiedRates)->ArgsProduct({{1, 2}, {0, 1}, {1, 16}})->Unit(benchmark::kMillisecond)->UseRealTime();

// The schedule: -j 1, synth only, block size range(0) (1: cold) and resume weight
// 10^-range(1), on `points` points.
void schedule(benchmark::State& state, const std::string& problem, const std::string& key, const std::string& range,
              std::size_t points) {
  run(state, problem, key + "=" + range + ":" + std::to_string(points), 1, false,
      static_cast<std::size_t>(state.range(0)), std::pow(10.0, -static_cast<double>(state.range(1))));
}
void BM_WarmSchedulePaper(benchmark::State& state) {
  schedule(state, "aerospace2023.json", "lmi.M2", "0.01:0.5", kPoints);
}
void BM_WarmScheduleCertified(benchmark::State& state) {
  schedule(state, "certified.json", "lmi.lipschitz.rates", "0.3:0.45", kPoints);
}
// The same ranges 8 times finer (steps of 0.0019 in M2, 0.0006 rad/s).
void BM_WarmSchedulePaperFine(benchmark::State& state) {
  schedule(state, "aerospace2023.json", "lmi.M2", "0.01:0.5", 8 * kPoints);
}
void BM_WarmScheduleCertifiedFine(benchmark::State& state) {
  schedule(state, "certified.json", "lmi.lipschitz.rates", "0.3:0.45", 8 * kPoints);
}
BENCHMARK(BM_WarmSchedulePaper)->ArgsProduct({{1, 4, 8, 16}, {2, 3, 4, 5}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_WarmScheduleCertified)->ArgsProduct({{1, 4, 8, 16}, {2, 3, 4, 5}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_WarmSchedulePaperFine)->ArgsProduct({{1, 8, 16}, {2, 3, 4, 5}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_WarmScheduleCertifiedFine)->ArgsProduct({{1, 8, 16}, {2, 3, 4, 5}})->Unit(benchmark::kMillisecond)->UseRealTime();

// A shard that holds no anchor pays one extra cold solve per block: shard 1/4 of the paper
// grid at block size range(1) (range(1) = 1: cold).
void BM_ShardWithoutAnchors(benchmark::State& state) {
  const nlohmann::json base = read_json_file(std::string(HELISYNTH_SOURCE_DIR) + "/problems/aerospace2023.json");
  SweepOptions options;
  options.warm_block = static_cast<std::size_t>(state.range(1));
  options.shard_index = 1;
  options.shard_count = 4;
  const SweepPlan plan(base, Grid({parse_vary("lmi.M2=0.01:0.5:" + std::to_string(4 * kPoints))}, false), options);
  const std::vector<std::size_t> indices = plan.indices();
  for (auto _ : state) {
    run_sweep(plan, indices, [&](const nlohmann::json& r) { benchmark::DoNotOptimize(r); });
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * indices.size()));
}
BENCHMARK(BM_ShardWithoutAnchors)->ArgsProduct({{1}, {1, 8, 16, 32}})->Unit(benchmark::kMillisecond)->UseRealTime();

// Where a point's time goes, stage by stage (microseconds per point, averaged), on the paper's
// M2 grid (range(0) = 0) or the certified rate grid (1), cold solves, with the certificate
// written as --certs does (serialised, not stored).
void BM_PointStages(benchmark::State& state) {
  const bool certified = state.range(0) != 0;
  const nlohmann::json base =
      read_json_file(std::string(HELISYNTH_SOURCE_DIR) + "/problems/" + (certified ? "certified.json" : "aerospace2023.json"));
  const SweepPlan plan(
      base, Grid({parse_vary(certified ? "lmi.lipschitz.rates=0.3:0.45:32" : "lmi.M2=0.01:0.5:32")}, false), {});
  using clock = std::chrono::steady_clock;
  double t_doc = 0, t_load = 0, t_build = 0, t_solve = 0, t_cert = 0, t_record = 0;
  std::size_t i = 0;
  auto lap = [](clock::time_point& since) {
    const clock::time_point now = clock::now();
    const double us = 1e6 * std::chrono::duration<double>(now - since).count();
    since = now;
    return us;
  };
  for (auto _ : state) {
    clock::time_point t = clock::now();
    const nlohmann::json doc = plan.point_document(i++ % 32);
    t_doc += lap(t);
    const Problem p = problem_from_json(doc);
    t_load += lap(t);
    const Lmi lmi = build_lmi(p.lmi);
    t_build += lap(t);
    const SolveResult r = solve_lmi(lmi, p.lmi.objective);
    t_solve += lap(t);
    const Certificate c = make_certificate(p, lmi, p.lmi.objective, r, false, {});
    const std::string text = to_json(c).dump(2);
    t_cert += lap(t);
    benchmark::DoNotOptimize(text.size());
    nlohmann::json record = {{"index", i},           {"values", {{"lmi.M2", doc["lmi"].value("M2", 0.0)}}},
                             {"status", c.status},   {"t", c.t},
                             {"gamma", c.decision.gamma}, {"eps", c.decision.epsilon},
                             {"M1", c.lmi_data.M1}, {"M2", c.lmi_data.M2},
                             {"newton", r.info.newton_iterations}, {"seconds", 0.0}};
    benchmark::DoNotOptimize(record.dump());
    t_record += lap(t);
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["us_substitute"] = t_doc / n;
  state.counters["us_load"] = t_load / n;
  state.counters["us_build_lmi"] = t_build / n;
  state.counters["us_solve"] = t_solve / n;
  state.counters["us_certificate_json"] = t_cert / n;
  state.counters["us_record_json"] = t_record / n;
}
BENCHMARK(BM_PointStages)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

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
