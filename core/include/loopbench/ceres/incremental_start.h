#pragma once

// The incremental start (Initialisation::kIncremental): the problem solved as a robot would see it, pose
// by pose in id order, so that each new stretch of dead reckoning is composed onto an estimate that is
// already near the optimum of what came before. On long landmark chains every batch start (file,
// odometry, tree, chordal) can leave Levenberg-Marquardt in a local minimum far above the optimum
// (docs/cli.md, "The starts"); this one follows the optimum as the problem grows.
//
// Schedule:
//   1. Every vertex gets the odometry start (model/initialise.h): poses composed along the odometry chain
//      from the gauge, points from their first observation.
//   2. Prefixes of the poses in id order are solved with Gauss-Newton (gn/gauss_newton.h) when they reach
//      first_solve_poses, then every time they have grown by the factor `growth`: n_1 = first_solve_poses,
//      n_{k+1} = max(n_k + 1, ceil(growth * n_k)), while n_k < the number of poses. A prefix problem holds
//      its poses, the pose edges between them, their observations and the points those see; the problem's
//      gauge vertices in it are held, and so is the lowest-id pose of any part of it that reaches none.
//   3. After each prefix solve the poses after the prefix, and the points no prefix pose sees, move
//      rigidly with the prefix's last pose: the same as composing their odometry onto the new estimate.
//      Held vertices never move.
//   4. The final solve of the whole problem is the engine's own (Ceres or gn started from here).
// With growth g the prefixes solved add up to at most about N / (g - 1) poses (10 N at the default 1.1),
// each solve starting near its optimum: the cost of a few batch solves.

#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "loopbench/model/initialise.h"
#include "loopbench/model/problem2d.h"

namespace loopbench {

struct IncrementalStartOptions {
  int first_solve_poses = 64;  // the first prefix solved (at least 2)
  double growth = 1.1;         // the next prefix solved has this many times the poses (> 1)
  // Per prefix solve (gn's options of the same names): a start needs no tight convergence.
  int max_iterations = 100;
  double function_tolerance = 1e-9;

  bool IsValid(std::string* error) const;
};

struct IncrementalStartSummary {
  std::vector<int> prefix_poses;  // the size of each prefix solved, in order
  int gn_iterations = 0;          // over all prefix solves
  double seconds = 0.0;
};

// Overwrites every estimate except the held vertices' with the incremental start (schedule above). Throws
// std::invalid_argument for invalid options or a malformed problem, InputError when a prefix's chi2 at its
// start is not finite.
IncrementalStartSummary InitialiseIncremental(const IncrementalStartOptions& options, Problem2D* problem);

// Any start: the model's batch starts (Initialise), or the incremental one with `options`. `summary`, when
// given, receives the incremental start's summary (empty for the others).
void InitialiseStart(Initialisation init, const IncrementalStartOptions& options, Problem2D* problem,
                     IncrementalStartSummary* summary = nullptr);

nlohmann::json ToJson(const IncrementalStartOptions& options);
nlohmann::json ToJson(const IncrementalStartSummary& summary);

}  // namespace loopbench
