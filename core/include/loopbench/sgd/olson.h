#pragma once

// Olson, Leonard & Teller, "Fast Iterative Alignment of Pose Graphs with Poor Initial Estimates", ICRA 2006:
// stochastic gradient descent on the global-relative incremental state (docs/sgd.md §1.2-§1.9). An
// iteration recomputes the preconditioner M and gamma (§1.4), then applies each constraint in turn (§1.3),
// spreading its clamped step over the increments it spans through WeightedPrefixTree (§1.8, O(log N)).
// Choices the paper leaves open, and ours: first pass iter = 1 (§1.5); file order or a reshuffle every pass
// (Options::order, §1.7); higher-id-first constraints inverted, not skipped (§1.3); M with the same W as the
// update (§1.4); W rotated by theta_a + theta_ab, as g2o's information needs (§1.3). Options::state picks
// the state space: the incremental one above, or the global and relative ones of the talk's state-space
// comparison (§1.12), with the same learning rate, preconditioner and clamp.

#include <cstddef>
#include <cstdint>
#include <string>

#include "loopbench/model/iterative.h"
#include "loopbench/model/problem2d.h"
#include "loopbench/sgd/constraint_store.h"

namespace loopbench {

struct SgdOptions {
  StoppingRule stopping;  // one iteration = one pass over every constraint
  enum class Order { kFile, kShuffled };
  Order order = Order::kFile;
  std::uint64_t seed = 1;  // for Order::kShuffled
  // incremental: world-frame increments along the id chain (Olson's, O(log N) a constraint); global: the
  // poses themselves (O(1)); relative: rigid-body transforms between consecutive poses (O(N)).
  enum class State { kIncremental, kGlobal, kRelative };
  State state = State::kIncremental;

  bool IsValid(std::string* error) const;
};

// Pose graphs only (throws std::invalid_argument when the problem has points: see sgd/lumped.h), with a
// gauge of one pose (throws when several vertices are fixed). The incremental state's root is the
// lowest-id pose; when the gauge is another pose, the result is moved rigidly so that the gauge pose keeps
// its estimate.
// "incremental", "global", "relative" ("invalid" for a value outside the enum).
const char* ToString(SgdOptions::State state);
// False (state untouched) for any other name.
bool ParseSgdState(const std::string& name, SgdOptions::State* state);

// Builds an SgdConstraintStore from the problem (sgd/constraint_store.h), runs the kernel on it and writes
// every iteration's poses back; chi2 is the problem's.
IterativeSummary SolveSgd(const SgdOptions& options, Problem2D* problem);

// The same kernel on a store, whose poses are the estimate; chi2 is Chi2(store). Pose 0 is the root and the
// gauge (the result is moved rigidly so that it keeps its estimate). `state_bytes`: the heap bytes of the
// engine's own state besides the store, at its peak within an iteration (incremental: 72 a pose; file order
// adds nothing per constraint, shuffled order 4 bytes).
IterativeSummary SolveSgd(const SgdOptions& options, SgdConstraintStore* store,
                          std::size_t* state_bytes = nullptr);

}  // namespace loopbench
