add_executable(olson2006 main.cc olson2006.cc)
target_link_libraries(olson2006 PRIVATE loopbench::core loopbench::report loopbench::sim loopbench::plots
                                        CLI11::CLI11)
loopbench_warnings(olson2006)
