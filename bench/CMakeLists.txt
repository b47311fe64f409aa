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
# The sources that perf_suite_slow shares unchanged are compiled once, in perf_suite_common.
add_library(perf_suite_common OBJECT perf_treemap.cc perf_core.cc perf_render.cc alloc_counter.cc)
target_link_libraries(perf_suite_common PUBLIC loopbench::core loopbench::report loopbench::sim loopbench::plots benchmark::benchmark)
loopbench_warnings(perf_suite_common)
add_executable(perf_suite perf_main.cc perf_iterative.cc)
target_link_libraries(perf_suite PRIVATE perf_suite_common)
loopbench_warnings(perf_suite)

# The gate's self-test variant (scripts/bench.sh selftest): the same suite with LOOPBENCH_PERF_SLOWDOWN,
# which does BM_Sgd's timed work three times (bench/perf_iterative.cc) and records test_slowdown=ON in the
# context. Test-only: never recorded as a baseline.
add_executable(perf_suite_slow perf_main.cc perf_iterative.cc)
target_link_libraries(perf_suite_slow PRIVATE perf_suite_common)
target_compile_definitions(perf_suite_slow PRIVATE LOOPBENCH_PERF_SLOWDOWN)
loopbench_warnings(perf_suite_slow)
