#pragma once

// The quick mode's check against Ceres: the whole (small) world kept as a Problem2D; Ceres on the
// treemap's own final leaves (the same linearisation) and on the nonlinear problem to convergence (the
// optimum, loopbench/experiments/map_quality.h, which also judges the treemap's map and dead reckoning's
// against it); dead reckoning's distance to the optimum as the yardstick. See Options::ceres_check.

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
  const std::vector<SE2>& true_poses() const { return true_poses_; }  // by pose id

 private:
  struct Point {
    Vector2 estimate;
    bool seen = false;
  };
  std::vector<SE2> poses_;
  std::vector<SE2> true_poses_;
  std::vector<Point> points_;  // by landmark id
  std::vector<PoseEdge> edges_;
  std::vector<Observation> observations_;  // point = landmark id
};

struct CheckResult {
  nlohmann::json json;
  bool passed = false;
};

// Consumes the recorder (its world and its poses' truth).
CheckResult CheckAgainstCeres(Slam2DDriver& driver, WorldRecorder&& recorder, const MillionWorld& world,
                              const Options& options);
std::string CheckSummary(const nlohmann::json& check);

}  // namespace loopbench::million_loop
