// Ipopt's linear solver inside the Newton steps: the dense LAPACK factorisation
// (LinearSolver::Dense, the default) against MUMPS on the same solves. Run the two
// interleaved so that machine load hits both alike, and report medians:
//   bench_linear_solver --benchmark_enable_random_interleaving=true
//       --benchmark_repetitions=9 --benchmark_report_aggregates_only=true
// "us_per_newton" is the solve time divided by its Newton iterations.
#include <benchmark/benchmark.h>

#include <string>

#include "helisynth/problem.hpp"
#include "helisynth/solve.hpp"
#include "support/lmi_fixtures.hpp"

namespace {

using namespace helisynth;

LmiParams printed_params(int n) {
  LmiParams p;
  p.M1 = 0.2;
  p.M2 = 0.3;
  p.channels = n;
  return p;
}

using helisynth::test::feasible_params;

// range(0): 0 dense, 1 MUMPS; range(1): channels; range(2): 1 reduced, 0 full.
template <LmiParams (*Make)(int)>
void BM_Newton(benchmark::State& state) {
  const Lmi lmi = build_lmi(Make(static_cast<int>(state.range(1))));
  SolverSettings s;
  s.newton.linear_solver = state.range(0) == 0 ? LinearSolver::Dense : LinearSolver::Mumps;
  s.reduce = state.range(2) == 1;
  SolveResult r;
  for (auto _ : state) {
    r = solve_lmi(lmi, Objective::Feasibility, s);
    benchmark::DoNotOptimize(r.t);
  }
  state.SetLabel(to_string(s.newton.linear_solver));
  state.counters["variables"] = s.reduce ? 9 : lmi.variables.count;
  state.counters["newton"] = r.info.newton_iterations;
  state.counters["us_per_newton"] = benchmark::Counter(
      r.info.newton_iterations, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK_TEMPLATE(BM_Newton, printed_params)
    ->Name("BM_PaperNewton")
    ->ArgNames({"mumps", "n", "reduced"})
    ->ArgsProduct({{0, 1}, {4}, {1, 0}})
    ->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_Newton, feasible_params)
    ->Name("BM_FeasibleNewton")
    ->ArgNames({"mumps", "n", "reduced"})
    ->ArgsProduct({{0, 1}, {4, 8}, {0}})
    ->Unit(benchmark::kMillisecond);

// The bundled paper problem through the loader, as `helisynth synth` solves it.
void BM_PaperFile(benchmark::State& state) {
  const Problem p = load_problem_file(std::string(HELISYNTH_SOURCE_DIR) + "/problems/aerospace2023.json");
  SolverSettings s;
  s.newton.linear_solver = state.range(0) == 0 ? LinearSolver::Dense : LinearSolver::Mumps;
  for (auto _ : state) {
    const Lmi lmi = build_lmi(p.lmi);
    SolveResult r = solve_lmi(lmi, Objective::Feasibility, s);
    benchmark::DoNotOptimize(r.t);
  }
  state.SetLabel(to_string(s.newton.linear_solver));
}
BENCHMARK(BM_PaperFile)->ArgName("mumps")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
