# loopbench::test_support: oracles and helpers that only the tests (and benchmarks) use, kept out of
# loopbench::core. Headers under include/loopbench/testing/.
add_library(loopbench_test_support STATIC src/dense_reference.cc)
add_library(loopbench::test_support ALIAS loopbench_test_support)
target_include_directories(loopbench_test_support PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(loopbench_test_support PUBLIC loopbench::core)
loopbench_warnings(loopbench_test_support)
