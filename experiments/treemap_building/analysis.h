#pragma once

// experiments/treemap_building: the numbers computed from finished runs (fits, errors, the per-step series
// as JSON). No solver runs here except the poses-only Ceres solve behind Chi2GivenLandmarks.

#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <vector>

#include "loopbench/geometry/se2.h"
#include "loopbench/model/problem2d.h"
#include "loopbench/treemap/cost_model.h"
#include "loopbench/treemap/slam2d_driver.h"

namespace loopbench::treemap_building {

// y ~ a + b f(x) by least squares, with R^2.
struct LineFit {
  double a = 0, b = 0, r2 = 0;
};
LineFit FitLine(const std::vector<double>& f, const std::vector<double>& y);

// RMS and max of |estimate - reference| over the entries both hold (NaN entries skipped); count of those.
struct Difference {
  double rms = 0, max = 0;
  int count = 0;
};
Difference PointDifference(const std::vector<Vector2>& estimate, const std::vector<Vector2>& reference);
// Positions only (theta ignored); entries where `use` is 0 are skipped (use empty: all).
Difference PositionDifference(const std::vector<SE2>& estimate, const std::vector<SE2>& reference,
                              const std::vector<char>& use = {});
// As PointDifference after the best rigid motion of the estimate onto the reference (2-D Procrustes).
Difference AlignedPointDifference(const std::vector<Vector2>& estimate,
                                  const std::vector<Vector2>& reference);
nlohmann::json ToJson(const Difference& d);

// min over the poses of chi2 with the landmarks held at `landmarks` (every point fixed, Ceres from
// `poses`): how well a landmark map explains the data whatever became of the poses (a marginalised pose
// keeps a stale estimate, so plain chi2 would charge the map for it). Returns -1 when some landmark is NaN.
double Chi2GivenLandmarks(const Problem2D& problem, const std::vector<SE2>& poses,
                          const std::vector<Vector2>& landmarks);

// Per-step times over repetitions of the same deterministic run: every component's per-step median.
std::vector<Slam2DStepRecord> MedianTrace(const std::vector<std::vector<Slam2DStepRecord>>& runs);

// What the driver's trace does not hold, read from the backend after each step (outside the timed parts).
struct StepExtra {
  int landmarks_seen = 0;  // landmarks known after the step
  int largest_passed = 0;  // the tree's k after the step
  std::int64_t qr = 0;     // node QRs the step ran (deterministic work counter)
  std::int64_t list_updates = 0;
  double cpu_seconds = 0;  // thread CPU time of the step (median over the timed runs)
};

// The per-step series as columns (one array per quantity), every `every`-th step and the last, times in
// microseconds: cpu_us is extra's CPU time, total_us and its split the driver's steady-clock parts.
nlohmann::json SeriesJson(const std::vector<Slam2DStepRecord>& trace, const std::vector<StepExtra>& extra,
                          int every);

// The first step (index into `steps`) that observes a landmark last observed more than `gap` steps before:
// where the first large loop closes. -1 when none does.
int FirstLoopClosure(const std::vector<Step>& steps, int gap);

// worst_case_cost against log(step): the fit, the linear fit for contrast, and ratios at steps 330 and
// 3300 (or the last step) of the cost and of its running maximum; the same fits over the steps before
// `first_loop_step` (FirstLoopClosure; -1: none), where the map has no large loop yet, and the largest node
// (k) there against the end. Per half-decade of steps: the cost's median and max, and the medians of k,
// of the worst path in units of model(k) (the cost over one QR of the largest node) and of the height.
nlohmann::json LogGrowthJson(const std::vector<Slam2DStepRecord>& trace, int first_loop_step,
                             const TreemapCostModel& model);

// With the tour driven `laps` times (BuildingOptions::laps, equal laps of steps): per lap the worst-case
// cost (median, max), the tree's height, k and leaves; and over the laps after the first (the map is
// complete, only poses are added) the fit a + b ln(step) and the last lap's median over the second's beside
// ln(last step) / ln(second lap's first step). Null for one lap.
nlohmann::json LapGrowthJson(const std::vector<Slam2DStepRecord>& trace, int laps);

// engine memory_bytes against landmarks seen and against steps (linear fits).
nlohmann::json MemoryGrowthJson(const std::vector<Slam2DStepRecord>& trace,
                                const std::vector<StepExtra>& extra);

// The backend's statistics as JSON.

// The problem at these estimates (theta wrapped), and its chi2.
Problem2D AtEstimates(Problem2D problem, const std::vector<SE2>& poses,
                      const std::vector<Vector2>& landmarks);
double Chi2At(Problem2D problem, const std::vector<SE2>& poses, const std::vector<Vector2>& landmarks);

// The driver's current estimate (Treemap::Estimate) against Ceres on exactly the driver's current leaves
// (docs/treemap.md §5): max abs differences over landmarks and the poses still represented, both minimum
// costs.
nlohmann::json LinearCheck(Slam2DDriver& driver, size_t poses, size_t points);

// Landmarks (raw and after rigid alignment) and pose positions (where use_poses, or all) against a
// reference.
nlohmann::json Against(const std::vector<SE2>& poses, const std::vector<Vector2>& landmarks,
                       const std::vector<SE2>& ref_poses, const std::vector<Vector2>& ref_landmarks,
                       const std::vector<char>& use_poses);

// Peak resident set of this process so far, and the current one, in MB.

}  // namespace loopbench::treemap_building
