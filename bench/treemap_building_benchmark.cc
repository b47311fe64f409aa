// treemap_building_benchmark: the treemap 2-D SLAM driver on the generated 29-room building (seed 1; the
// world of experiments/treemap_building), apart from the gated perf_suite so that its baseline is not
// touched. Variants 0 exact, 1 default, 2 sparsified. BM_BuildingStep (one step in the middle, replayed
// from the same state; manual time), BM_BuildingFullEstimate, BM_BuildingRun; the benchmarks and their
// counters: docs/performance.md §treemap_building_benchmark.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <vector>

#include "alloc_counter.h"
#include "loopbench/sim/building.h"
#include "loopbench/treemap/slam2d_driver.h"
#include "treemap_counters.h"

namespace loopbench {
namespace {

// The robot's steps (model/step.h; the building's poses are in id order, each linked to the previous one by
// odometry).
const std::vector<Step>& Steps() {
  static const std::vector<Step> steps = RobotSteps(GenerateBuilding(BuildingOptions{}).problem);
  return steps;
}

Slam2DOptions Variant(int variant) {
  Slam2DOptions options;
  options.marginalize_poses = variant != 0;
  options.sparsify = variant == 2;
  return options;
}

std::unique_ptr<Slam2DDriver> Replay(int variant, size_t steps) {
  auto driver = std::make_unique<Slam2DDriver>(Variant(variant));
  for (size_t k = 0; k < steps; ++k) driver->Step(Steps()[k]);
  return driver;
}

// perf_suite's treemap counters, and the driver's list updates and the largest node passed up.
void ReportDelta(benchmark::State& state, const TreemapStats& before, const TreemapStats& after) {
  bench::ReportTreemap(state, before, after);
  state.counters["list_updates"] = static_cast<double>(after.list_updates - before.list_updates);
  state.counters["largest_passed"] = after.largest_passed;
}

void ReportAllocations(benchmark::State& state, const bench::AllocationCounts& counts) {
  state.counters["alloc_count"] = static_cast<double>(counts.allocations);
  state.counters["alloc_bytes"] = static_cast<double>(counts.bytes);
}

void BM_BuildingStep(benchmark::State& state) {
  const int variant = static_cast<int>(state.range(0));
  const size_t middle = Steps().size() / 2;
  TreemapStats before, after;
  for (auto _ : state) {
    const std::unique_ptr<Slam2DDriver> driver = Replay(variant, middle);
    before = driver->treemap().stats();
    const Slam2DStepRecord& record = driver->Step(Steps()[middle]);
    state.SetIterationTime(record.total_seconds());
    after = driver->treemap().stats();
  }
  ReportDelta(state, before, after);
  const std::unique_ptr<Slam2DDriver> driver = Replay(variant, middle);
  bench::AllocationCounts allocations;
  {
    bench::AllocationScope scope;
    driver->Step(Steps()[middle]);
    allocations = scope.counts();
  }
  ReportAllocations(state, allocations);
  state.counters["step"] = static_cast<double>(middle);
}
BENCHMARK(BM_BuildingStep)
    ->ArgName("variant")
    ->DenseRange(0, 2)
    ->UseManualTime()
    ->Iterations(10)
    ->Unit(benchmark::kMicrosecond);

void BM_BuildingFullEstimate(benchmark::State& state) {
  const std::unique_ptr<Slam2DDriver> driver = Replay(static_cast<int>(state.range(0)), Steps().size());
  Treemap& tree = driver->treemap();
  tree.Update();
  const TreemapStats before = tree.stats();
  for (auto _ : state) benchmark::DoNotOptimize(tree.Estimate().data());
  // Per call: the counters over the timed loop divided by its iterations.
  TreemapStats after = tree.stats();
  const auto n = static_cast<std::int64_t>(state.iterations());
  after.back_substitutions =
      before.back_substitutions + (after.back_substitutions - before.back_substitutions) / n;
  ReportDelta(state, before, after);
  bench::AllocationCounts allocations;
  {
    bench::AllocationScope scope;
    tree.Estimate();
    allocations = scope.counts();
  }
  ReportAllocations(state, allocations);
}
BENCHMARK(BM_BuildingFullEstimate)->ArgName("variant")->DenseRange(0, 2)->Unit(benchmark::kMicrosecond);

void BM_BuildingRun(benchmark::State& state) {
  const int variant = static_cast<int>(state.range(0));
  TreemapStats after;
  for (auto _ : state) {
    std::unique_ptr<Slam2DDriver> driver = Replay(variant, Steps().size());
    benchmark::DoNotOptimize(driver->EstimateAll());
    after = driver->treemap().stats();
  }
  ReportDelta(state, TreemapStats{}, after);
  state.counters["steps"] = static_cast<double>(Steps().size());
}
BENCHMARK(BM_BuildingRun)->ArgName("variant")->DenseRange(0, 2)->Iterations(2)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace loopbench

BENCHMARK_MAIN();
