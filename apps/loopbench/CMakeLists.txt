add_executable(loopbench
  main.cc
  common.cc
  solve_command.cc
  stats_command.cc
  convert_command.cc
  generate_command.cc
  generate_million_command.cc
  render_command.cc
)
target_link_libraries(loopbench PRIVATE loopbench::core loopbench::report loopbench::sim loopbench::plots
                                        loopbench::experiments_common CLI11::CLI11)
loopbench_warnings(loopbench)
