#pragma once

// The test oracle for the treemap backend (docs/treemap.md §1.5, TmTreemap::computeEstimateByQR): every leaf
// stacked into one dense system [A | b], solved by column-pivoted Householder QR in double precision.

#include <Eigen/Core>
#include <vector>

#include "loopbench/treemap/backend.h"

namespace loopbench {

struct DenseSolution {
  Eigen::VectorXd estimate;   // by variable id, size = largest id + 1; ids no leaf uses are NaN
  double minimum_cost = 0.0;  // ||A x - b||^2 at the estimate
};

// Throws std::invalid_argument on a malformed leaf and std::runtime_error when the stacked system does not
// have full column rank over the used variables.
DenseSolution SolveDense(const std::vector<TreemapLeaf>& leaves);

}  // namespace loopbench
