#include "loopbench/ceres/linear_solve.h"

#include "ceres/ceres_module.h"

namespace loopbench {

// The work is in the Ceres module (ceres_module.cc).
LinearSolveResult SolveLeavesWithCeres(const std::vector<TreemapLeaf>& leaves,
                                       const LinearSolveOptions& options) {
  LinearSolveResult result;
  internal::LoadCeresModule().solve_leaves(leaves, options, &result);
  return result;
}

}  // namespace loopbench
