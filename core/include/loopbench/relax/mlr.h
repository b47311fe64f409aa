#pragma once

// Multi-level relaxation (Frese, Larsson & Duckett, IEEE T-RO 21(2), 2005): a multigrid V-cycle on the
// linearised pose-graph system with Gauss-Seidel smoothing. See the .cc for every choice the sources leave
// open.
//
// One iteration (cycle): linearise loopbench's chi2 at the current estimate (H Delta = -g, 3x3 blocks, gauge
// poses fixed), build the coarse levels by Galerkin products (H_c = P^T H P) with P merging pairs of
// consecutive non-gauge poses in id order, run one V-cycle from Delta = 0 (block Gauss-Seidel smoothing,
// exact dense LDLT solve on the coarsest level), and add Delta to the poses (theta not wrapped). No line
// search, step clamp or damping: from a poor start (raw odometry) it may converge to a wrong, folded map,
// the failure Olson et al. 2006 are recalled to report (docs/sgd.md §3.2).

#include <string>

#include "loopbench/model/iterative.h"
#include "loopbench/model/problem2d.h"

namespace loopbench {

struct MlrOptions {
  // One iteration = relinearise + one V-cycle. The engine adds no stopping rule of its own (default: 100
  // cycles, no time budget, no tolerance).
  StoppingRule stopping;
  // Forward block Gauss-Seidel sweeps on every level but the coarsest, before restricting (pre) and after
  // adding the coarse correction (post). Both >= 0; a level with pre = post = 0 only passes its residual on.
  int pre_smoothing_sweeps = 1;
  int post_smoothing_sweeps = 1;
  // Coarsen until a level has at most this many poses (>= 1), then solve it exactly (dense LDLT of
  // 3n x 3n). If the whole problem is that small, a cycle is a Gauss-Newton step.
  int coarsest_size = 8;
  bool IsValid(std::string* error) const;
};

// Pose graphs only (throws std::invalid_argument when the problem has points, or the options are invalid).
IterativeSummary SolveMlr(const MlrOptions& options, Problem2D* problem);

}  // namespace loopbench
