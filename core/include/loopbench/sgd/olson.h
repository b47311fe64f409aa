#pragma once

// Olson, Leonard & Teller, "Fast Iterative Alignment of Pose Graphs with Poor Initial Estimates", ICRA 2006:
// stochastic gradient descent on the global-relative incremental state (docs/sgd.md §1.2-§1.9).
//
// Each iteration: recompute the diagonal preconditioner M (a difference array over the increments each
// constraint spans) and gamma (per-dimension minimum of diag(W)); then, for each constraint (a, b) in turn,
// r = (p_a (+) t_ab) - p_b (theta wrapped), W = B Omega B^T the constraint's information in the world frame
// (B = blockdiag(R(theta_a + theta_ab), 1): g2o's error is expressed in the frame of p_a (+) t_ab), d = 2 W
// r, and per dimension beta = (b - a) d / (gamma * iter), clamped to |beta| <= |r|, spread over the
// increments a+1..b in proportion to 1/M (WeightedPrefixTree, O(log N) per constraint).
//
// Choices the paper leaves open, and ours: the first pass uses iter = 1 (TORO starts at 2); constraints
// go in file order or are reshuffled every pass (Options::order); constraints given with the higher id
// first are inverted (z -> z^-1, Omega -> Ad(z)^-T Omega Ad(z)^-1), not skipped; M uses the same W as the
// update. Olson states Sigma in a's frame and rotates by theta_a alone; we rotate by theta_a + theta_ab
// because loopbench's information is g2o's (identical for isotropic x/y information such as M3500's). The
// root of the incremental state is the lowest-id pose; when the problem's gauge is another pose, the result
// is moved rigidly so that the gauge pose keeps its estimate.

#include <cstdint>
#include <string>

#include "loopbench/model/iterative.h"
#include "loopbench/model/problem2d.h"

namespace loopbench {

struct SgdOptions {
  StoppingRule stopping;  // one iteration = one pass over every constraint
  enum class Order { kFile, kShuffled };
  Order order = Order::kFile;
  std::uint64_t seed = 1;  // for Order::kShuffled

  bool IsValid(std::string* error) const;
};

// Pose graphs only (throws std::invalid_argument when the problem has points: see sgd/lumped.h), with a
// gauge of one pose (throws when several vertices are fixed).
IterativeSummary SolveSgd(const SgdOptions& options, Problem2D* problem);

}  // namespace loopbench
