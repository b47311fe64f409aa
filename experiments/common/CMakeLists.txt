# loopbench::experiments_common: code the experiments and the loopbench command share that may know the
# engines (plots/ must not): e.g. treemap's growing map as a plots MapSnapshot.
add_library(loopbench_experiments_common STATIC
  src/map_quality.cc
  src/map_snapshot.cc
  src/run_support.cc
  src/stall_monitor.cc
)
add_library(loopbench::experiments_common ALIAS loopbench_experiments_common)
target_include_directories(loopbench_experiments_common
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(loopbench_experiments_common PUBLIC loopbench::core loopbench::plots)
loopbench_warnings(loopbench_experiments_common)
find_package(Threads REQUIRED)
target_link_libraries(loopbench_experiments_common PUBLIC Threads::Threads)
