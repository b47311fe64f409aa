add_executable(complexity main.cc complexity.cc engines.cc worlds.cc summary.cc)
target_link_libraries(complexity PRIVATE loopbench::core loopbench::sim CLI11::CLI11)
# The million world's generator is being written; until sim/src/million.cc exists the sweep skips those worlds.
if(EXISTS "${PROJECT_SOURCE_DIR}/sim/src/million.cc")
  target_compile_definitions(complexity PRIVATE LOOPBENCH_HAVE_MILLION)
endif()
loopbench_warnings(complexity)
