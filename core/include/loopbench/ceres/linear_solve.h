#pragma once

// Ceres on a treemap's linear system: min sum over leaves ||a x_variables - b||^2 (treemap/backend.h), one
// linear residual block per leaf over scalar parameter blocks, sparse normal Cholesky. The independent check
// behind "treemap equals a batch solve of the same linearisation" (docs/treemap.md §5): the treemap and this
// see exactly the same rows, so any difference is the solvers'.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "loopbench/treemap/backend.h"

namespace loopbench {

struct LinearSolveOptions {
  int max_iterations = 20;  // Levenberg-Marquardt iterations; a linear problem needs one or two
  int num_threads = 1;
};

struct LinearSolveResult {
  Eigen::VectorXd estimate;   // by variable id, size = largest id + 1; ids no leaf uses are NaN
  double minimum_cost = 0.0;  // ||A x - b||^2 at the estimate (twice Ceres' cost)
  int iterations = 0;
  bool converged = false;
  std::string termination;  // Ceres' message
};

// Starts from x = 0. Throws std::invalid_argument on a malformed leaf (as SolveDense does).
LinearSolveResult SolveLeavesWithCeres(const std::vector<TreemapLeaf>& leaves,
                                       const LinearSolveOptions& options = {});

}  // namespace loopbench
