#pragma once

// Each engine's map against the ML optimum of the same data (the complexity sweep's quality column, the
// building's and the million loop's quality blocks). The EKF and the CEKF keep only the current pose, and
// treemap with marginalisation keeps stale estimates of the poses it dropped, so every engine is judged on
// its landmarks L: chi2_L(L) = min over every pose of chi2(poses, L), a
// Ceres solve with the landmarks held fixed and every pose free (pose 0 too: a rigid motion of the whole map
// costs nothing). chi2_L(L*) = chi2*, and Delta chi2_L = chi2_L - chi2* >= 0 counts against
// dof_L = 2 n - 3 (landmark scalars less the rigid motion). Estimates with poses (dead reckoning, Ceres)
// also get the full measure of model/quality.h. The optimum: Ceres, to convergence, from the lowest of the
// candidates' estimates.

#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "loopbench/ceres/ground_truth.h"
#include "loopbench/model/problem2d.h"
#include "loopbench/model/quality.h"

namespace loopbench::experiments {

struct QualityOptions {
  int max_landmarks = 12000;         // callers give larger worlds no batch solve (million:1x4 has 10,416)
  int max_iterations = 2000;         // the optimum's Levenberg-Marquardt iterations
  int profile_iterations = 500;      // each poses-given-landmarks solve's
  std::string progress = "quality";  // the tag of the progress lines (run_support.h Progress)
};

struct QualityCandidate {
  std::string engine;
  std::vector<Vector2> landmarks;   // by landmark id (a non-finite entry: the map is incomplete)
  const Problem2D* full = nullptr;  // the whole estimate (poses too), when the engine has one
};

// `problem` with its landmarks at `landmarks` and every pose re-estimated given them (no pose fixed; each
// starts where its own measurements put it, or by odometry from the previous one). With `held` (indices
// into problem.points), only those landmarks are held; the others start at `landmarks` and are
// re-estimated with the poses (a subset of the map judged on its own). Throws std::invalid_argument when
// the sizes differ or an index is out of range.
Problem2D ProfilePoses(const Problem2D& problem, const std::vector<Vector2>& landmarks, int max_iterations,
                       GroundTruthRun* run, const std::vector<int>* held = nullptr);

// chi2 of `profiled` (ProfilePoses') against the optimum, dof_L = 2 n - 3, aligned landmark RMS.
MapQuality LandmarkQuality(const Problem2D& profiled, const Problem2D& optimum, const Problem2D* truth);

// `problem`: the world as a batch problem (BuildProblem), `truth` optional. Returns
// {"optimum": {chi2_star, start, iterations, converged, ...},
//  "rows": [{"engine", "landmarks_only": MapQuality, "full": MapQuality or null}, ...]}.
// With `optimum`, the optimum's estimate is also stored there (unchanged when there is none).
nlohmann::json QualityTable(const Problem2D& problem, const Problem2D* truth,
                            const std::vector<QualityCandidate>& candidates, const QualityOptions& options,
                            Problem2D* optimum = nullptr);

}  // namespace loopbench::experiments
