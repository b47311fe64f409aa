# Figure programs: map panels for the papers' figures (the charts are plots/charts/*.py).
add_executable(olson_panels olson_panels.cc)
target_link_libraries(olson_panels PRIVATE loopbench::core loopbench::report loopbench::sim loopbench::plots
                                           CLI11::CLI11)
loopbench_warnings(olson_panels)
