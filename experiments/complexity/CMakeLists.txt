add_executable(complexity main.cc complexity.cc engines.cc worlds.cc summary.cc)
target_link_libraries(complexity PRIVATE loopbench::core loopbench::report loopbench::sim CLI11::CLI11)
loopbench_warnings(complexity)
