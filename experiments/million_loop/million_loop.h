#pragma once

// experiments/million_loop: treemap on the million-landmark loop (docs/treemap.md §3b; sim/million.h), the
// original's run F. The world is streamed into the 2-D landmark driver one step at a time, as the robot
// would see it: per-story selective estimate every step, poses marginalised, sparsification on, a full
// estimate (every landmark) at waypoints and elevators. The files it writes are listed at Run() below; the
// reference run: results/million_loop/README.md.
// The Options struct is the experiment's whole configuration and is echoed into the JSON.

#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <string>

#include "frames.h"
#include "loopbench/sim/million.h"
#include "loopbench/treemap/backend.h"

namespace loopbench::million_loop {

struct Options {
  MillionOptions world;
  // The driver (the 1 M test's create(...): window 3, sparsification distance 4 m, prior 1e-4 I).
  int window = 3;
  bool sparsify = true;
  double sparsification_distance = 4.0;
  double first_pose_variance = 1e-4;
  double budget_factor = 2.0;  // TreemapOptions::budget_factor (the optimiser's per-step effort)
  TreemapOptions::Storage storage = TreemapOptions::Storage::kDouble;  // the factors' precision
  // Exact rotation of joined leaves (Slam2DOptions::rotate_joined_threshold, rad; 0 off), at most
  // rotate_max_leaves a step (0: no cap), fitting at most rotate_checks leaves a step (0: all).
  double rotate_joined = 0.0;
  int rotate_max_leaves = 0;
  int rotate_checks = 64;
  // Reporting.
  int block = 200;                // steps per row (the original's .dat rows)
  int full_estimate_every = 1;    // time a full estimate at every k-th waypoint; 0: only at the end
  int memory_walk_every = 50000;  // steps between walks over the tree (O(n): height, k, engine bytes)
  int loop_gap = 5000;            // re-observing a landmark unseen for this many steps closes a loop
  double slow_step_ms = 10;       // steps slower than this (thread CPU) are listed with their kernel time,
                                  // faults and the stalls seen meanwhile (slow_steps.h)
  int checkpoint_seconds = 600;   // write million_loop.partial.json this often during the run (0: never)
  // Quick-mode check: keep the world, solve it with Ceres (the treemap's own leaves, and the nonlinear
  // optimum) and compare. The run fails when the treemap differs from Ceres on the same linearisation by
  // more than linear_tolerance, or when its RMS landmark distance to the optimum exceeds
  // optimum_fraction x that of dead reckoning (the treemap keeps each leaf's first linearisation, so with
  // run F's heading drift between revisits it is metres, not millimetres, from the optimum; reported).
  // The check also judges the treemap's map and dead reckoning's against the optimum (Delta chi2, per dof,
  // aligned RMS: "ceres_check"/"quality"), and the start story's snapshots against the optimum of the data
  // seen by then ("ceres_check"/"start_story"); without it the JSON's "quality" says why there is none.
  bool ceres_check = false;
  double linear_tolerance = 1e-5;  // m, max abs landmark difference (normal equations over ~10 km of path)
  double optimum_fraction = 0.5;
  FrameOptions frames;  // video frames of the current story (frames.h); off unless frames.dir is set
  std::string out_dir = "out/million_loop";
  std::string command_line;  // for provenance

  bool IsValid(std::string* error) const;
};

nlohmann::json ToJson(const Options& options);

struct Result {
  std::string summary;  // human-readable, also written as out_dir/summary.md
  bool check_passed = true;
};

// Writes under out_dir:
//   million_loop.json  provenance, options, world counts beside the original's, one row per `block` steps
//                      as columns ("blocks": {"step": [...], ...}; times in ms to the microsecond: slowest
//                      step and its parts, the parts' means, worst-case cost, n, m, p, leaves, peak RSS),
//                      the full estimates at waypoints, engine memory walks, the loop-closure events (the
//                      final one named with its time), the steps over slow_step_ms ("slow_steps"),
//                      totals, and (ceres_check) the comparison with Ceres.
//   million_loop.partial.json  the same so far, every checkpoint_seconds during the run ("partial": true).
//   start_{before,after}.{json,png}  the start story's landmark estimates beside their truth just before
//                      the final loop closes and after the run, drawn over the floor plan; with ceres_check
//                      also against the optimum of the data seen by then and of all the data (figure (c),
//                      from the quick world).
// Throws std::invalid_argument on invalid options, std::runtime_error on I/O errors.
Result Run(const Options& options);

}  // namespace loopbench::million_loop
