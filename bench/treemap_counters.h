#pragma once

// The treemap counters that both treemap benchmarks report (perf_treemap.cc in perf_suite, and
// treemap_building_benchmark.cc); docs/performance.md lists them.

#include <benchmark/benchmark.h>

#include "loopbench/treemap/backend.h"

namespace loopbench::bench {

// The work done between two stats of one tree (qr_count, back_substitutions), and the tree's shape and
// memory after it (leaves, height, largest_node, memory_bytes, leaf_bytes, factor_bytes: the conditionals
// and the marginals).
inline void ReportTreemap(benchmark::State& state, const TreemapStats& before, const TreemapStats& after) {
  state.counters["qr_count"] = static_cast<double>(after.qr_count - before.qr_count);
  state.counters["back_substitutions"] =
      static_cast<double>(after.back_substitutions - before.back_substitutions);
  state.counters["leaves"] = after.leaves;
  state.counters["height"] = after.height;
  state.counters["largest_node"] = after.largest_node;
  state.counters["memory_bytes"] = static_cast<double>(after.memory_bytes);
  state.counters["leaf_bytes"] = static_cast<double>(after.leaf_bytes);
  state.counters["factor_bytes"] = static_cast<double>(after.conditional_bytes + after.marginal_bytes);
}

}  // namespace loopbench::bench
