loopbench_experiment(complexity SOURCES complexity.cc engines.cc worlds.cc summary.cc)
