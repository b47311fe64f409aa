// The core's shared paths: chi2 evaluation, a Ceres ground-truth solve and reading a g2o file. Counters
// (from one untimed run) check that the work done is the same: chi2 values, Ceres iterations, the file's
// size and record counts, heap allocations.

#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "loopbench/ceres/ground_truth.h"
#include "loopbench/io/g2o.h"
#include "loopbench/model/chi2.h"
#include "loopbench/sim/small_world.h"
#include "perf_support.h"

namespace loopbench::bench {
namespace {

// 300 poses and 80 landmarks: a landmark problem (both residual kinds) that Ceres solves in tens of ms.
const Problem2D& SmallWorld300() {
  static const Problem2D world = [] {
    SmallWorldOptions options;
    options.poses = 300;
    options.landmarks = 80;
    options.seed = 7;
    return GenerateSmallWorld(options).problem;
  }();
  return world;
}

void BM_Chi2(benchmark::State& state) {
  const Problem2D& world = state.range(0) == 0 ? Manhattan1000() : SmallWorld300();
  for (auto _ : state) benchmark::DoNotOptimize(Chi2(world));
  AllocationCounts allocations;
  double chi2 = 0.0;
  {
    AllocationScope scope;
    chi2 = Chi2(world);
    allocations = scope.counts();
  }
  state.counters["chi2"] = chi2;
  state.counters["edges"] = world.num_edges();
  state.counters["alloc_count"] = static_cast<double>(allocations.allocations);
  state.SetItemsProcessed(state.iterations() * world.num_edges());
}
// 0: the Manhattan pose graph; 1: the small landmark world.
BENCHMARK(BM_Chi2)->ArgName("world")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

void BM_CeresSolve(benchmark::State& state) {
  GroundTruthOptions options;
  options.initialisations = {Initialisation::kOdometry};
  options.num_threads = 1;
  for (auto _ : state) {
    state.PauseTiming();
    Problem2D problem = SmallWorld300();
    state.ResumeTiming();
    benchmark::DoNotOptimize(SolveGroundTruth(options, &problem).best().final_chi2);
  }
  Problem2D problem = SmallWorld300();
  GroundTruthSummary summary;
  AllocationCounts allocations;
  {
    AllocationScope scope;
    summary = SolveGroundTruth(options, &problem);
    allocations = scope.counts();
  }
  state.counters["initial_chi2"] = summary.best().initial_chi2;
  state.counters["final_chi2"] = summary.best().final_chi2;
  state.counters["ceres_iterations"] = summary.best().iterations;
  state.counters["vertices"] = problem.num_vertices();
  ReportAllocations(state, allocations);
}
BENCHMARK(BM_CeresSolve)->Unit(benchmark::kMillisecond);

// The Manhattan world written once to a temporary g2o file, read back each iteration (from the page
// cache: this measures parsing and validation, not the disk).
void BM_ReadG2o(benchmark::State& state) {
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("loopbench_perf_" + std::to_string(getpid()) + ".g2o");
  WriteG2oFile(Manhattan1000(), path.string());
  for (auto _ : state) benchmark::DoNotOptimize(ReadG2oFile(path.string()).num_edges());
  AllocationCounts allocations;
  Problem2D read;
  {
    AllocationScope scope;
    read = ReadG2oFile(path.string());
    allocations = scope.counts();
  }
  const auto bytes = static_cast<double>(std::filesystem::file_size(path));
  std::filesystem::remove(path);
  state.counters["file_bytes"] = bytes;
  state.counters["vertices"] = read.num_vertices();
  state.counters["edges"] = read.num_edges();
  state.counters["chi2"] = Chi2(read);
  ReportAllocations(state, allocations);
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(bytes));
}
BENCHMARK(BM_ReadG2o)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace loopbench::bench
