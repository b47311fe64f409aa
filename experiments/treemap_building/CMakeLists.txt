loopbench_experiment(treemap_building SOURCES treemap_building.cc variant.cc analysis.cc summary.cc LIBS loopbench::plots)
