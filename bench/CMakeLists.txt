add_executable(core_benchmark core_benchmark.cc)
target_link_libraries(core_benchmark PRIVATE loopbench::core loopbench::sim benchmark::benchmark)
loopbench_warnings(core_benchmark)

add_executable(olson_benchmark olson_benchmark.cc)
target_link_libraries(olson_benchmark PRIVATE loopbench::core loopbench::sim benchmark::benchmark)
loopbench_warnings(olson_benchmark)

# Treemap on the building (experiments/treemap_building's world): outside the gated perf_suite, so that
# results/bench/'s baseline stays as recorded. alloc_counter.cc interposes malloc, as in perf_suite.
add_executable(treemap_building_benchmark treemap_building_benchmark.cc alloc_counter.cc)
target_link_libraries(treemap_building_benchmark PRIVATE loopbench::core loopbench::sim benchmark::benchmark)
loopbench_warnings(treemap_building_benchmark)

# The performance-tracking suite that scripts/bench.sh runs and scripts/bench_compare.py gates (README
# "Performance tracking"). alloc_counter.cc interposes malloc (glibc), which the sanitizers also do.
add_executable(perf_suite
  perf_main.cc
  perf_iterative.cc
  perf_treemap.cc
  perf_core.cc
  perf_render.cc
  alloc_counter.cc
)
target_link_libraries(perf_suite PRIVATE loopbench::core loopbench::report loopbench::sim loopbench::plots benchmark::benchmark)
loopbench_warnings(perf_suite)
