add_executable(million_loop main.cc million_loop.cc snapshot.cc check.cc frames.cc)
target_link_libraries(million_loop PRIVATE loopbench::core loopbench::report loopbench::sim loopbench::plots
                                           CLI11::CLI11)
loopbench_warnings(million_loop)
