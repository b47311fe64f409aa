#pragma once

// Online SGD on the incremental state, after Olson, Leonard & Teller, "Spatially-adaptive learning rates for
// online incremental SLAM" (RSS 2007): poses and constraints arrive in pose order (model/step.h); every
// increment keeps its accumulated information (its confidence), a new constraint's step is sized by that
// information along its loop, and each step then does a bounded number of single-pose Gauss-Newton
// relaxations (and, optionally, refresh updates of earlier constraints over the volatile suffix). The rule
// is ours where the paper could not be read: docs/sgd.md §5.

#include <functional>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "loopbench/model/problem2d.h"
#include "loopbench/model/step.h"

namespace loopbench {

class SgdIncremental;

struct SgdIncrementalOptions {
  // Updates of earlier constraints per step, besides the step's own constraints (each applied once).
  // Off by default: their resting point is not the optimum (docs/sgd.md §5.4).
  int updates_per_step = 0;
  // Single-pose Gauss-Newton relaxations per step, each over the pose's own links (docs/sgd.md §5.3).
  int relaxations_per_step = 2000;
  // A refreshed constraint's step is this fraction of its information-sized step (docs/sgd.md §5.2).
  double relaxation = 0.5;
  // ... and 1 / (1 + decay * t) of that after the constraint's t-th refresh (0: no decay).
  double decay = 0.0;
  // A pose region stays volatile while some update in it moves a pose by more than this many standard
  // deviations of that update's constraint (per dimension).
  double volatile_sigmas = 0.05;
  // Full passes over every constraint after the last step (outside the steps; 0: none).
  int final_passes = 0;
  // Called after every step outside its timing (experiments read the estimate there).
  std::function<void(const SgdIncremental&, int step)> step_observer;

  bool IsValid(std::string* error) const;
};

struct SgdIncrementalSummary {
  int steps = 0;
  int constraints = 0;
  long long updates = 0;             // constraint updates in the steps
  int max_updates_in_a_step = 0;     // at most the step's links + updates_per_step
  long long increments_touched = 0;  // sum over updates of the poses written (the work of a step)
  long long max_increments_in_a_step = 0;
  long long relaxations = 0;  // single-pose relaxations in the steps
  int final_passes = 0;
  double step_seconds = 0.0;  // sum over the steps (steady clock)
  double mean_step_seconds = 0.0;
  double max_step_seconds = 0.0;
  int slowest_step = -1;
  double final_pass_seconds = 0.0;
  double seconds = 0.0;  // steps + final passes
  double initial_chi2 = 0.0;
  double incremental_chi2 = 0.0;  // after the last step
  double final_chi2 = 0.0;        // after the final passes
};

class SgdIncremental {
 public:
  // Throws std::invalid_argument for invalid options.
  explicit SgdIncremental(const SgdIncrementalOptions& options);
  ~SgdIncremental();
  SgdIncremental(const SgdIncremental&) = delete;
  SgdIncremental& operator=(const SgdIncremental&) = delete;

  // Adds the step's pose and links, then does the bounded refresh. Throws std::invalid_argument for
  // observations (pose graphs only), a link that does not join the new pose to a known earlier one, a
  // repeated pose id, or a first step with links.
  void Apply(const Step& step);
  // `passes` full passes over every constraint in arrival order (not bounded: after the run).
  void Refine(int passes);

  int size() const;  // poses so far
  // The pose of the step with this id (throws std::out_of_range for an unknown id).
  SE2 Pose(int id) const;
  // Every pose so far, in step order, with the ids of those steps.
  std::vector<SE2> Poses() const;
  const std::vector<int>& ids() const;
  // Counters of the last Apply and in total (updates, increments touched).
  int last_step_updates() const;
  long long last_step_increments() const;
  long long updates() const;
  long long increments_touched() const;
  int last_step_relaxations() const;  // at most relaxations_per_step
  long long relaxations() const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

// Feeds the problem (a pose graph whose gauge is one pose) to SgdIncremental step by step in pose id order
// (ProblemStepSource), times each step, runs the final passes and writes the estimate back; a gauge other
// than the first pose keeps its estimate by a rigid move of the map at the end. Throws std::invalid_argument
// for invalid options, no poses, points or observations, or a gauge of several vertices; InputError (file,
// line) for a pose with no edge to an earlier one.
SgdIncrementalSummary SolveSgdIncremental(const SgdIncrementalOptions& options, Problem2D* problem);

nlohmann::json ToJson(const SgdIncrementalOptions& options);
nlohmann::json ToJson(const SgdIncrementalSummary& summary);

}  // namespace loopbench
