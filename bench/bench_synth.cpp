// Benchmarks of the LMI solve: the paper's printed problem, the helicopter LMI at n channels
// through the n = 1 reduction (default) and in full (SolverSettings::reduce = false), and the
// phase-2 objectives. Report medians:
//   --benchmark_repetitions=N --benchmark_report_aggregates_only=true
// "us_per_newton" is the solve time divided by its Newton iterations (the per-iteration cost
// including every fixed cost of the solve).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "helisynth/problem.hpp"
#include "helisynth/solve.hpp"
#include "solver/barrier.hpp"
#include "support/lmi_fixtures.hpp"

namespace {

using namespace helisynth;

void record(benchmark::State& state, const Lmi& lmi, const SolveResult& r) {
  state.counters["variables"] = lmi.variables.count;
  state.counters["newton"] = r.info.newton_iterations;
  state.counters["us_per_newton"] = benchmark::Counter(
      r.info.newton_iterations, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

// The paper's problem file as bundled, through the loader: what `helisynth synth` solves.
void BM_SynthPaperProblem(benchmark::State& state) {
  const Problem p = load_problem_file(std::string(HELISYNTH_SOURCE_DIR) + "/problems/aerospace2023.json");
  for (auto _ : state) {
    const Lmi lmi = build_lmi(p.lmi);
    SolveResult r = solve_lmi(lmi, Objective::Feasibility);
    benchmark::DoNotOptimize(r.t);
  }
}
BENCHMARK(BM_SynthPaperProblem)->Unit(benchmark::kMillisecond);

// Issue 15's benchmark instance: the polytopic rate bound, 64 vertex blocks of 32 x 32 (always
// solved in full). Target: at most 1 s per synth on this machine.
void BM_PolytopicBenchmark(benchmark::State& state) {
  const Problem p = load_problem_file(std::string(HELISYNTH_SOURCE_DIR) + "/problems/polytopic-0.5.json");
  for (auto _ : state) {
    const Lmi lmi = build_lmi(p.lmi);
    SolveResult r = solve_lmi(lmi, Objective::Feasibility);
    benchmark::DoNotOptimize(r.t);
    record(state, lmi, r);
  }
}
BENCHMARK(BM_PolytopicBenchmark)->Unit(benchmark::kMillisecond)->Iterations(1);

using helisynth::test::feasible_params;

LmiParams printed_params(int n) {
  LmiParams p;
  p.M1 = 0.2;
  p.M2 = 0.3;
  p.channels = n;
  return p;
}

// MODEL.md 4b's worked example (M1 = 0, rate box 0.2 rad/s, attitude box (0.1, 0.1) rad,
// eps1 = eps2 = 1, the rest free in [0.01, 1000]) in the sound form, and the paper form on the
// same data: issue 14's target is the sound form within 1.5x of the paper form.
LmiParams worked_example_params(int n, LmiForm form) {
  LmiParams p;
  p.M1 = 0.0;
  p.M2 = 0.009519262;
  p.delta = 0.1430098;
  p.form = form;
  p.channels = n;
  for (int i = 2; i < kMaxEpsilon; ++i) p.epsilon[static_cast<std::size_t>(i)] = EpsilonSpec{true, 1.0, 0.01, 1000.0};
  return p;
}
LmiParams sound_params(int n) { return worked_example_params(n, LmiForm::Sound); }
LmiParams paper_same_data_params(int n) { return worked_example_params(n, LmiForm::Paper); }

template <LmiParams (*Make)(int), bool kReduce>
void BM_Solve(benchmark::State& state) {
  const Lmi lmi = build_lmi(Make(static_cast<int>(state.range(0))));
  SolverSettings s;
  s.reduce = kReduce;
  SolveResult r;
  for (auto _ : state) {
    r = solve_lmi(lmi, Objective::Feasibility, s);
    benchmark::DoNotOptimize(r.t);
  }
  record(state, lmi, r);
}
// The paper's LMI at every n of `compare_peers.py --scaling`, which runs these alternately
// with cvxopt for its warm-solve columns.
BENCHMARK_TEMPLATE(BM_Solve, printed_params, true)->Name("BM_PrintedReduced")->Arg(1)->Arg(2)->Arg(3)->Arg(4)->Arg(6)->Arg(8)->Arg(12)->Arg(16)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_Solve, printed_params, false)->Name("BM_PrintedFull")->Arg(1)->Arg(2)->Arg(3)->Arg(4)->Arg(6)->Arg(8)->Arg(12)->Arg(16)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_Solve, sound_params, true)->Name("BM_SoundReduced")->Arg(4)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_Solve, paper_same_data_params, true)->Name("BM_PaperSameDataReduced")->Arg(4)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_Solve, feasible_params, true)->Name("BM_FeasibleReduced")->Arg(4)->Arg(16)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_Solve, feasible_params, false)->Name("BM_FeasibleFull")->Arg(1)->Arg(2)->Arg(4)->Arg(8)->Arg(16)->Unit(benchmark::kMillisecond);
// n = 32 (4135 variables, a 4135 x 4135 dense Newton system) takes about a minute: one
// iteration per repetition.
BENCHMARK_TEMPLATE(BM_Solve, feasible_params, false)->Name("BM_FeasibleFull")->Arg(32)->Iterations(1)->Unit(benchmark::kMillisecond);

// One evaluation of the full-n barrier with its gradient and Hessian (what each Newton
// iteration asks of src/barrier.cpp), at x = 0 and t one above the largest eigenvalue.
void BM_BarrierDerivatives(benchmark::State& state) {
  const Lmi lmi = build_lmi(feasible_params(static_cast<int>(state.range(0))));
  Eigen::VectorXd z = Eigen::VectorXd::Zero(lmi.variables.count + 1);
  double top = -1e300;
  for (const auto& b : lmi.blocks)
    if (b.relaxed) top = std::max(top, Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(b.evaluate(z.head(lmi.variables.count))).eigenvalues().maxCoeff());
  for (int e : lmi.variables.eps)
    if (e >= 0) z[e] = 1.0;
  z[lmi.variables.count] = top + 2.0;
  detail::BarrierFunction f(lmi, detail::BarrierMode::Feasibility, 0.5, 0.0, 1e3);
  for (auto _ : state) {
    if (!f.evaluate(z.data())) state.SkipWithError("outside the domain");
    benchmark::DoNotOptimize(f.gradient().data());
    benchmark::DoNotOptimize(f.hessian().data());
  }
  state.counters["variables"] = lmi.variables.count;
}
// Constructing the barrier (structure detection, buffers): once per centring step.
void BM_BarrierSetup(benchmark::State& state) {
  const Lmi lmi = build_lmi(feasible_params(static_cast<int>(state.range(0))));
  for (auto _ : state) {
    detail::BarrierFunction f(lmi, detail::BarrierMode::Feasibility, 0.5, 0.0, 1e3);
    benchmark::DoNotOptimize(f.dimension());
  }
}
BENCHMARK(BM_BarrierSetup)->Arg(1)->Arg(4)->Arg(16)->Unit(benchmark::kMicrosecond);

BENCHMARK(BM_BarrierDerivatives)->Arg(1)->Arg(4)->Arg(8)->Arg(16)->Arg(32)->Unit(benchmark::kMillisecond);

// problems/default.json's LMI for each objective (0 feasibility, 1 max-decay, 2 analytic centre).
void BM_DefaultObjective(benchmark::State& state) {
  const Problem p = load_problem_file(std::string(HELISYNTH_SOURCE_DIR) + "/problems/default.json");
  const Lmi lmi = build_lmi(p.lmi);
  const Objective obj[] = {Objective::Feasibility, Objective::MaxDecay, Objective::AnalyticCenter};
  SolveResult r;
  for (auto _ : state) {
    r = solve_lmi(lmi, obj[state.range(0)]);
    benchmark::DoNotOptimize(r.t);
  }
  record(state, lmi, r);
}
BENCHMARK(BM_DefaultObjective)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

// A sweep over M2 (problems/default.json's LMI, M2 = 0.010, 0.0105, ..., 0.0145), each
// problem started cold (range(0) = 0) or from its neighbour's solution at mu = 10^-range(0).
// Counters: total Newton iterations of the sweep, and how many solves kept the warm start.
void BM_SweepM2(benchmark::State& state) {
  const Problem base = load_problem_file(std::string(HELISYNTH_SOURCE_DIR) + "/problems/default.json");
  const int k = static_cast<int>(state.range(0));
  int newton = 0;
  int warm = 0;
  for (auto _ : state) {
    newton = 0;
    warm = 0;
    Eigen::VectorXd previous;
    for (int i = 0; i < 10; ++i) {
      LmiParams p = base.lmi;
      p.M2 = 0.010 + 0.0005 * i;
      const Lmi lmi = build_lmi(p);
      const SolveResult r = k == 0 || previous.size() == 0
                                ? solve_lmi(lmi, Objective::Feasibility)
                                : solve_lmi(lmi, Objective::Feasibility, {}, WarmStart{previous, std::pow(10.0, -k)});
      newton += r.info.newton_iterations;
      warm += r.info.warm_started ? 1 : 0;
      previous = r.x;
      benchmark::DoNotOptimize(r.t);
    }
  }
  state.counters["newton"] = newton;
  state.counters["warm_kept"] = warm;
}
BENCHMARK(BM_SweepM2)->DenseRange(0, 6)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
