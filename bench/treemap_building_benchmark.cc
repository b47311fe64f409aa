// treemap_building_benchmark: the treemap 2-D SLAM driver on the generated 29-room building (seed 1; the
// world of experiments/treemap_building), apart from the gated perf_suite so that its baseline is not
// touched. Variants as in the experiment: 0 exact (every pose kept), 1 default (old poses marginalised by
// joins), 2 sparsified.
//
//   BM_BuildingStep:         one driver step in the middle of the run. The driver cannot be copied (the
//                            backend's hook points at it), so every iteration builds a fresh driver and
//                            replays the steps before the middle untimed; the timed step therefore always
//                            starts from the same state. Manual time: the driver's own timed parts of that
//                            step (bookkeeping, relinearisation, update, estimate; experiment's definition).
//                            A fixed iteration count, since each replay costs half a run.
//   BM_BuildingFullEstimate: Treemap::Estimate of every variable at the end of the run (up-to-date tree:
//                            back-substitution only).
//   BM_BuildingRun:          every step of the run, then a full estimate.
//
// Counters come from the benchmark's own deterministic work (the tree is the same on every iteration):
// qr_count, list_updates and back_substitutions deltas over the timed part, leaves, height, largest_node,
// largest_passed, memory_bytes of the tree after it, and the heap allocations of one untimed repeat.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <vector>

#include "alloc_counter.h"
#include "loopbench/sim/building.h"
#include "loopbench/treemap/slam2d_driver.h"

namespace loopbench {
namespace {

// The robot's steps, cut as treemap/solve.h cuts them (the building's poses are in id order, each linked
// to the previous one by odometry).
const std::vector<Slam2DStep>& Steps() {
  static const std::vector<Slam2DStep> steps = [] {
    const Problem2D problem = GenerateBuilding(BuildingOptions{}).problem;
    std::vector<Slam2DStep> s(problem.poses.size());
    for (size_t k = 0; k < s.size(); ++k) {
      s[k].pose = static_cast<int>(k);
      s[k].first_pose = problem.poses[k].estimate;
    }
    for (const PoseEdge& e : problem.edges)
      s[static_cast<size_t>(std::max(e.from, e.to))].links.push_back(
          {e.from, e.to, e.measurement, e.information});
    for (const Observation& o : problem.observations)
      s[static_cast<size_t>(o.pose)].observations.push_back({o.point, o.measurement, o.information});
    return s;
  }();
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

void ReportDelta(benchmark::State& state, const TreemapStats& before, const TreemapStats& after) {
  state.counters["qr_count"] = static_cast<double>(after.qr_count - before.qr_count);
  state.counters["list_updates"] = static_cast<double>(after.list_updates - before.list_updates);
  state.counters["back_substitutions"] =
      static_cast<double>(after.back_substitutions - before.back_substitutions);
  state.counters["leaves"] = after.leaves;
  state.counters["height"] = after.height;
  state.counters["largest_node"] = after.largest_node;
  state.counters["largest_passed"] = after.largest_passed;
  state.counters["memory_bytes"] = static_cast<double>(after.memory_bytes);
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
