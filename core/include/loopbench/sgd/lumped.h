#pragma once

// Landmark problems for pose-graph engines, as Olson et al. 2006 do it ("marginalize features, leaving only
// the trajectory; then compute features"): the point observations are lumped into pose-to-pose
// constraints, a pose-graph engine optimises the poses, and every point is then recomputed from the
// optimised poses. Which pose pairs get a constraint, how its relative pose and information are fitted and
// how shared observations are divided: docs/sgd.md §1.10. The problem's own pose-pose edges are kept as
// they are.

#include "loopbench/model/problem2d.h"

namespace loopbench {

struct LumpedGraph {
  Problem2D pose_graph;  // the same poses (same order and ids), own edges plus lumped ones, no points
  int lumped_edges = 0;
  int skipped_pairs = 0;  // linked pairs with fewer than two shared landmarks
};

// Throws InputError (naming the problem's source) when the lumped pose graph is not connected.
LumpedGraph LumpLandmarks(const Problem2D& problem);

// Sets every point of `problem` that is not fixed to its least-squares position given the poses (the
// information-weighted mean of R_i z + t_i over its observations).
void RecomputePoints(Problem2D* problem);

}  // namespace loopbench
