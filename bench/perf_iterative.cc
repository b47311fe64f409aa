// The iterative batch engines on the 1000-pose Manhattan world from dead reckoning: a fixed number of SGD
// iterations, Gauss-Seidel sweeps and MLR cycles per benchmark iteration (the engine's own chi2
// evaluations for its trace included, the copy of the input excluded). Counters, from one untimed run:
// initial and final chi2, iterations to reach a chi2 threshold within that fixed count, and the run's heap
// allocations.

#include <benchmark/benchmark.h>

#include "loopbench/relax/gauss_seidel.h"
#include "loopbench/relax/mlr.h"
#include "loopbench/sgd/olson.h"
#include "perf_support.h"

namespace loopbench::bench {
namespace {

// A chi2 level each engine reaches inside its iteration count on this world (dead reckoning starts at
// 4.4e6, 2900 x the constraints), so that a change in how fast an engine converges moves the counter.
constexpr double kThresholdFactor = 25.0;  // x the number of constraints

// perf_suite_slow (bench/CMakeLists.txt) does BM_Sgd's timed work three times per iteration: a planted
// slowdown of about x3 for the gate's self-test (scripts/bench.sh selftest). Counters are unchanged.
#ifdef LOOPBENCH_PERF_SLOWDOWN
constexpr int kSgdTimedRuns = 3;
#else
constexpr int kSgdTimedRuns = 1;
#endif

template <typename Solve>
void Measure(benchmark::State& state, Solve&& solve, int timed_runs = 1) {
  const Problem2D& world = Manhattan1000();
  for (auto _ : state) {
    for (int run = 0; run < timed_runs; ++run) {
      state.PauseTiming();
      Problem2D p = world;
      state.ResumeTiming();
      benchmark::DoNotOptimize(solve(&p).final_chi2);
    }
  }
  Problem2D p = world;
  IterativeSummary summary;
  AllocationCounts allocations;
  {
    AllocationScope scope;
    summary = solve(&p);
    allocations = scope.counts();
  }
  state.counters["iterations"] = summary.iterations;
  state.counters["initial_chi2"] = summary.initial_chi2;
  state.counters["final_chi2"] = summary.final_chi2;
  state.counters["iterations_to_threshold"] =
      IterationsToReach(summary, kThresholdFactor * static_cast<double>(world.num_edges()));
  state.counters["constraints"] = world.num_edges();
  ReportAllocations(state, allocations);
}

void BM_Sgd(benchmark::State& state) {
  SgdOptions options;
  options.stopping.max_iterations = static_cast<int>(state.range(0));
  Measure(state, [&](Problem2D* p) { return SolveSgd(options, p); }, kSgdTimedRuns);
}
BENCHMARK(BM_Sgd)->ArgName("iterations")->Arg(50)->Unit(benchmark::kMillisecond);

void BM_GaussSeidel(benchmark::State& state) {
  GaussSeidelOptions options;
  options.stopping.max_iterations = static_cast<int>(state.range(0));
  Measure(state, [&](Problem2D* p) { return SolveGaussSeidel(options, p); });
}
BENCHMARK(BM_GaussSeidel)->ArgName("sweeps")->Arg(50)->Unit(benchmark::kMillisecond);

void BM_Mlr(benchmark::State& state) {
  MlrOptions options;
  options.stopping.max_iterations = static_cast<int>(state.range(0));
  Measure(state, [&](Problem2D* p) { return SolveMlr(options, p); });
}
BENCHMARK(BM_Mlr)->ArgName("cycles")->Arg(10)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace loopbench::bench
