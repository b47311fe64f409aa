loopbench_experiment(olson2006 SOURCES olson2006.cc levels.cc quality.cc scale.cc state_space.cc LIBS loopbench::plots)
