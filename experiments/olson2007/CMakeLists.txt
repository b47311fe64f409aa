loopbench_experiment(olson2007 SOURCES olson2007.cc online.cc summary.cc)
