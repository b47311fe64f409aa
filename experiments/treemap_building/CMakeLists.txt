loopbench_experiment(treemap_building SOURCES treemap_building.cc variant.cc analysis.cc building_quality.cc summary.cc LIBS loopbench::plots)
