loopbench_experiment(olson2006 SOURCES olson2006.cc LIBS loopbench::plots)
