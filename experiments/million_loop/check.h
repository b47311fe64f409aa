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
// their first observation (ids = poses + landmark id, poses counting those in the problem).
class WorldRecorder {
 public:
  void Add(const MillionStep& step);
  // The first `steps` steps (-1: all): their poses, the odometry between them, their observations and the
  // landmarks those see (the data an online estimate had before step `steps`). Throws
  // std::invalid_argument when more steps are asked for than were added.
  Problem2D Build(int steps = -1) const;
  // `built` (one of Build's problems) with every pose and landmark at its truth.
  Problem2D Truth(const Problem2D& built, const MillionWorld& world) const;
  int steps() const { return static_cast<int>(poses_.size()); }

 private:
  struct Point {
    Vector2 estimate;
    int first_pose = -1;  // -1: never seen
  };
  std::vector<SE2> poses_;
  std::vector<SE2> true_poses_;
  std::vector<Point> points_;  // by landmark id
  std::vector<PoseEdge> edges_;
  std::vector<Observation> observations_;  // point = landmark id, in step order
};

// The treemap's map at one moment of the run: landmarks 0 .. landmarks - 1 from the tree's full estimate
// (the driver's stored estimates, and so the run, are left as they are), by landmark id (NaN: not in the
// driver yet). Take it before the driver takes step `step`.
struct MapMoment {
  int step = -1;
  std::vector<Vector2> landmarks;
};
MapMoment TakeMapMoment(Slam2DDriver& driver, int step, int landmarks);

// The start story judged against an optimum: the treemap's and the optimum's positions of its landmarks (in
// the snapshot's order) and the numbers (JudgeStory's beside the whole map's QualityTable).
struct StoryCheck {
  std::vector<Vector2> estimate, optimum;
  nlohmann::json json;
};

// The start story's landmarks (`ids`, landmark ids) of `treemap` (by landmark id) against the optimum of
// `problem` (a WorldRecorder problem; `optimum` the same at the optimum, `truth` at the truth): the
// Delta chi2 of those landmarks (chi2 with them held at the treemap's estimate, every pose and other
// landmark re-estimated, less chi2*; dof = 2 n - 3), their RMS distance to the optimum and to the truth,
// raw and after the rigid alignment that fits them best. `check` gets the positions (its json is left as
// it is). Throws std::logic_error for a landmark the problem lacks or the treemap has no estimate of.
nlohmann::json JudgeStory(const Problem2D& problem, const Problem2D& optimum, const Problem2D& truth,
                          const std::vector<Vector2>& treemap, const std::vector<int>& ids,
                          StoryCheck* check);

struct CheckResult {
  nlohmann::json json;
  bool passed = false;
  StoryCheck before, after;  // empty when there was no start story snapshot
};

// `before`: the treemap's map just before the start story's final loop (step -1: none), `before_ids` and
// `after_ids` the start story's landmarks in its two snapshots. The before snapshot is judged against the
// optimum of the data seen by then (WorldRecorder::Build(before.step)), the after one against the whole
// world's.
CheckResult CheckAgainstCeres(Slam2DDriver& driver, const WorldRecorder& recorder, const MillionWorld& world,
                              const Options& options, const MapMoment& before,
                              const std::vector<int>& before_ids, const std::vector<int>& after_ids);
std::string CheckSummary(const nlohmann::json& check);

}  // namespace loopbench::million_loop
