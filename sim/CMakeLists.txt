add_library(loopbench_sim STATIC
  src/random.cc
  src/small_world.cc
  src/manhattan.cc
  src/building.cc
  src/building_plan.cc
  src/sim_common.cc src/million.cc src/million_plan.cc src/million_sensor.cc src/million_world.cc
)
add_library(loopbench::sim ALIAS loopbench_sim)
target_include_directories(loopbench_sim PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(loopbench_sim PUBLIC loopbench::core)
loopbench_warnings(loopbench_sim)
