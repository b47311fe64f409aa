#pragma once

// Shared inputs and helpers of the performance suite (perf_suite). Every input is generated from a fixed
// seed, so each benchmark's counters are the same on every run of the same binary; the counters are
// computed by one untimed run (CountedRun), never from the timed loop, whose iteration count depends on
// the clock.

#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "alloc_counter.h"
#include "loopbench/model/iterative.h"
#include "loopbench/model/problem2d.h"

namespace loopbench::bench {

// The 1000-pose Manhattan world (seed 1) at dead reckoning: the iterative engines' input.
const Problem2D& Manhattan1000();

// The first iteration whose chi2 is at most `threshold` (0 when the start already is), or
// trace.size() when none is: a deterministic "iterations to reach" for a fixed iteration count.
int IterationsToReach(const IterativeSummary& summary, double threshold);

// Puts the counts of an AllocationScope into the benchmark's counters (alloc_count, alloc_bytes,
// alloc_peak_bytes).
void ReportAllocations(benchmark::State& state, const AllocationCounts& counts);

}  // namespace loopbench::bench
