#pragma once

// Ceres ground truth: batch nonlinear least squares minimising exactly loopbench's chi2 (model/chi2.h):
// every residual is the g2o error of model/residuals.h whitened by U, where Omega = U^T U, so that
// |r|^2 = e^T Omega e and Ceres' cost equals chi2 / 2. Poses are 3-vectors (x, y, theta) on a manifold whose
// Plus wraps theta; points are 2-vectors. Sparse normal Cholesky (SuiteSparse), Levenberg-Marquardt. The
// gauge (Problem2D::GaugePoses and fixed points) is held constant.
//
// With several initialisations ("ground truth" mode) each is solved from its own start, the lowest final
// chi2 wins, and the Summary says when the runs ended in different minima. The incremental start solves
// growing prefixes of the poses with Gauss-Newton before the Ceres solve (ceres/incremental_start.h).

#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "loopbench/ceres/incremental_start.h"
#include "loopbench/model/initialise.h"
#include "loopbench/model/problem2d.h"

namespace loopbench {

struct GroundTruthOptions {
  // Starts to try, in order. "best" is {kFile, kOdometry, kTree, kChordal, kIncremental}.
  std::vector<Initialisation> initialisations = {Initialisation::kFile};
  // The incremental start's schedule (used only when it is one of the initialisations).
  IncrementalStartOptions incremental;
  // Maximum Levenberg-Marquardt iterations per start.
  int max_iterations = 200;
  // Ceres' convergence tolerances (relative cost change, gradient max-norm, relative step).
  double function_tolerance = 1e-12;
  double gradient_tolerance = 1e-12;
  double parameter_tolerance = 1e-12;
  // Two runs are "different minima" when their final chi2 differ by more than this fraction of the best.
  double minima_tolerance = 1e-6;
  int num_threads = 1;

  static std::vector<Initialisation> Best();
  bool IsValid(std::string* error) const;
};

struct GroundTruthRun {
  Initialisation initialisation = Initialisation::kFile;
  double initial_chi2 = 0.0;
  double final_chi2 = 0.0;
  int iterations = 0;
  double seconds = 0.0;  // initialisation + solve
  bool converged = false;
  std::string termination;  // Ceres' message
  IncrementalStartSummary start;  // the incremental start's prefix solves (empty for the other starts)
};

struct GroundTruthSummary {
  std::vector<GroundTruthRun> runs;
  int best_run = -1;             // index into runs
  bool distinct_minima = false;  // the runs did not all end at the best chi2
  double seconds = 0.0;          // all runs

  const GroundTruthRun& best() const { return runs.at(best_run); }
  std::string BriefReport() const;
};

// Solves from each start in options.initialisations and leaves the best estimate in *problem. The problem
// must be valid (model/validate.h).
GroundTruthSummary SolveGroundTruth(const GroundTruthOptions& options, Problem2D* problem);

nlohmann::json ToJson(const GroundTruthOptions& options);
nlohmann::json ToJson(const GroundTruthSummary& summary);

}  // namespace loopbench
