loopbench_experiment(million_loop SOURCES million_loop.cc snapshot.cc check.cc frames.cc slow_steps.cc LIBS loopbench::plots)
