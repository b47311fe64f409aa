#pragma once

// Treemap as a batch engine: any 2-D landmark or pose-graph Problem2D is fed to the Slam2DDriver step by
// step, in pose id order, as a robot would have produced it. Pose i's step holds every pose edge whose newer
// pose (in id order) is i, whichever way round the file writes it, plus every observation made from pose i;
// the first pose's prior sits at its estimate in the problem (the gauge). The final estimate is written back
// into the problem.

#include <functional>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "loopbench/model/problem2d.h"
#include "loopbench/treemap/slam2d_driver.h"

namespace loopbench {

struct TreemapSolveOptions {
  // driver.marginalize_poses is decided by `marginalize` below.
  Slam2DOptions driver;
  enum class Marginalize {
    // Landmark problems whose pose edges all join poses adjacent in id order (pure odometry, the 2DL case);
    // never for pose graphs, whose loop closures may reach any earlier pose.
    kAuto,
    kYes,
    kNo,
  };
  Marginalize marginalize = Marginalize::kAuto;
  // Gauss-Newton passes after the last step: every leaf still relinearisable is relinearised at the full
  // estimate, then the full estimate is recomputed; chi2 is recorded after each.
  int final_relinearizations = 0;
  // `converged` when the last pass changed chi2 by at most this fraction.
  double convergence_tolerance = 1e-6;
  // Called after every step with the driver holding that step's (selective) estimate, outside the step's
  // timing (video frames). The driver is const, so an observer cannot change the result.
  std::function<void(const Slam2DDriver&, const Slam2DStepRecord&)> step_observer;

  bool IsValid(std::string* error) const;
};

struct TreemapSummary {
  int steps = 0;
  int pose_edges = 0;
  int observations = 0;
  bool marginalize_poses = false;
  // Timed parts only (never the chi2 evaluations or the per-step tree statistics).
  double seconds = 0.0;       // steps + final estimate + relinearisation passes
  double step_seconds = 0.0;  // sum over the steps
  double final_estimate_seconds = 0.0;
  double relinearization_seconds = 0.0;
  double median_step_seconds = 0.0;
  double slowest_step_seconds = 0.0;
  int slowest_step = -1;
  double initial_chi2 = 0.0;                 // the problem's estimate as given
  double incremental_chi2 = 0.0;             // after the last step and a full estimate
  std::vector<double> relinearization_chi2;  // after each final pass
  double final_chi2 = 0.0;
  bool converged = false;  // final_relinearizations ran and the last changed chi2 by <= the tolerance
  // Poses no leaf uses any more: their estimates in the problem are the last the driver saw before they were
  // dropped, so chi2 counts them stale. Zero without joins (and so always while Optimize() does none).
  int dropped_poses = 0;
  int sparsified_poses = 0;
  Slam2DStats driver;
  std::vector<Slam2DStepRecord> trace;  // one row per step

  std::string BriefReport() const;
};

// Throws InputError (file, the pose's line) when some pose after the first has no edge to an earlier pose in
// id order; InputError (file, the line of the record with the strongest information) when an elimination
// is rank deficient in double precision (information ratios beyond what treemap resolves);
// std::invalid_argument when options are invalid, the problem has no poses, or its gauge is not a single
// pose (fixed points or several fixed poses). A single fixed pose other than the first is honoured by
// moving the final map rigidly so that it keeps its estimate (chi2 does not change).
TreemapSummary SolveTreemap(const TreemapSolveOptions& options, Problem2D* problem);

// The backend's counters (worst_case_cost in modelled seconds).
nlohmann::json ToJson(const TreemapStats& stats);
nlohmann::json ToJson(const Slam2DStats& stats);  // the driver's counters, without the backend's
nlohmann::json ToJson(const TreemapSolveOptions& options);
// Includes "trace" (one object per step); callers writing it elsewhere erase it.
nlohmann::json ToJson(const TreemapSummary& summary);

}  // namespace loopbench
