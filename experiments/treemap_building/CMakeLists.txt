add_executable(treemap_building main.cc treemap_building.cc variant.cc analysis.cc summary.cc)
target_link_libraries(treemap_building PRIVATE loopbench::core loopbench::report loopbench::sim loopbench::plots
                                               loopbench::experiments_common CLI11::CLI11)
loopbench_warnings(treemap_building)
