#pragma once

// The steps of a million-loop run slower than a threshold, each with what the thread did meanwhile (user
// and kernel time, page faults, context switches), its parts, and how much of it the stall monitor saw
// the whole process held up (loopbench/experiments/stall_monitor.h).

#include <nlohmann/json_fwd.hpp>
#include <vector>

#include "loopbench/experiments/stall_monitor.h"
#include "loopbench/treemap/slam2d_driver.h"

namespace loopbench::million_loop {

class SlowSteps {
 public:
  explicit SlowSteps(double threshold_seconds) : threshold_(threshold_seconds) {}

  // One step, timed from wall clock `wall_start` for `wall` seconds and `cpu` seconds of thread CPU.
  void Add(int step, double wall_start, double wall, double cpu, const experiments::ThreadUsage& usage,
           const Slam2DStepRecord& record);
  // {"threshold_ms", "steps": [...], "over_21_ms", "over_21_ms_without_stall", "stalls": {...}}.
  nlohmann::json ToJson(const experiments::StallMonitor& monitor) const;

 private:
  struct Step {
    int step = 0;
    double wall_start = 0, wall = 0, cpu = 0;
    experiments::ThreadUsage usage;
    Slam2DStepRecord record;
  };
  double threshold_;
  std::vector<Step> steps_;
};

}  // namespace loopbench::million_loop
