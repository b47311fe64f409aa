#pragma once

// The quick mode's check against Ceres: the whole (small) world kept as a Problem2D; Ceres on the
// treemap's own final leaves (the same linearisation) and on the nonlinear problem started from the
// treemap's estimates (the optimum); dead reckoning's distance to the optimum as the yardstick. See
// Options::ceres_check.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "loopbench/model/problem2d.h"
#include "loopbench/sim/million.h"

namespace loopbench {
class Slam2DDriver;
}

namespace loopbench::million_loop {

struct Options;

// Collects the streamed steps into a g2o-style problem: dead-reckoned poses (ids = pose), landmarks at
// their first observation (ids = poses + landmark id).
class WorldRecorder {
 public:
  void Add(const MillionStep& step);
  Problem2D Build() &&;

 private:
  struct Point {
    Vector2 estimate;
    bool seen = false;
  };
  std::vector<SE2> poses_;
  std::vector<Point> points_;  // by landmark id
  std::vector<PoseEdge> edges_;
  std::vector<Observation> observations_;  // point = landmark id
};

struct CheckResult {
  nlohmann::json json;
  bool passed = false;
};

CheckResult CheckAgainstCeres(Slam2DDriver& driver, Problem2D problem, const MillionWorld& world,
                              const Options& options);
std::string CheckSummary(const nlohmann::json& check);

}  // namespace loopbench::million_loop
