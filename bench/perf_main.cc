// perf_suite: the performance-tracking suite (README "Performance tracking"). One binary for every engine's
// hot paths; scripts/bench.sh runs it and scripts/bench_compare.py gates it against results/bench/.
//
// Besides Google Benchmark's own context, the JSON's context records what the gate needs to decide whether
// two runs are comparable: cpu_model and cores (the machine label is derived from them), git_sha,
// build_type, compiler, flags, and test_slowdown (ON only in perf_suite_slow, the gate's self-test variant).

#include <benchmark/benchmark.h>
#include <sched.h>

#include <fstream>
#include <string>

#include "loopbench/report/build_info.h"
#include "loopbench/sim/manhattan.h"
#include "perf_support.h"

namespace loopbench::bench {

const Problem2D& Manhattan1000() {
  static const Problem2D world = [] {
    ManhattanOptions options;
    options.poses = 1000;
    options.seed = 1;
    return GenerateManhattan(options).problem;
  }();
  return world;
}

int IterationsToReach(const IterativeSummary& summary, double threshold) {
  for (const TracePoint& p : summary.trace) {
    if (p.chi2 <= threshold) return p.iteration;
  }
  return static_cast<int>(summary.trace.size());
}

void ReportAllocations(benchmark::State& state, const AllocationCounts& counts) {
  state.counters["alloc_count"] = static_cast<double>(counts.allocations);
  state.counters["alloc_bytes"] = static_cast<double>(counts.bytes);
  state.counters["alloc_peak_bytes"] = static_cast<double>(counts.peak_bytes);
}

namespace {

std::string CpuModel() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("model name", 0) == 0) {
      const size_t colon = line.find(':');
      if (colon == std::string::npos) break;
      const size_t start = line.find_first_not_of(" \t", colon + 1);
      return start == std::string::npos ? "unknown" : line.substr(start);
    }
  }
  return "unknown";
}

// The CPUs this process may run on (what nproc prints), not the machine's total.
int Cores() {
  cpu_set_t set;
  CPU_ZERO(&set);
  return sched_getaffinity(0, sizeof(set), &set) == 0 ? CPU_COUNT(&set) : 0;
}

void AddContext() {
  const BuildInfo& build = GetBuildInfo();
  benchmark::AddCustomContext("cpu_model", CpuModel());
  benchmark::AddCustomContext("cores", std::to_string(Cores()));
  benchmark::AddCustomContext("git_sha", build.git_sha);
  benchmark::AddCustomContext("build_type", build.build_type);
  benchmark::AddCustomContext("compiler", build.compiler);
  benchmark::AddCustomContext("flags", build.flags);
#ifdef LOOPBENCH_PERF_SLOWDOWN
  benchmark::AddCustomContext("test_slowdown", "ON");
#else
  benchmark::AddCustomContext("test_slowdown", "OFF");
#endif
}

}  // namespace
}  // namespace loopbench::bench

int main(int argc, char** argv) {
  loopbench::bench::AddContext();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
