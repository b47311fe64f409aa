#pragma once

// experiments/treemap_building: Frese's treemap on the 29-room building (docs/treemap.md §3a, our stand-in
// for the DLR data set: sim/building.h), incrementally, one leaf per robot step, in three variants:
//   exact       every pose kept (no joins can drop one), no sparsification;
//   default     old poses marginalised by joins (the 2DL driver), no sparsification;
//   sparsified  as default, plus pose sparsification (§1.10).
// For each: the per-step series (time and its split, tree height, largest node, modelled worst-case cost,
// leaves, memory), totals (median and slowest step, full estimate), the tree's k, memory, and accuracy:
// against a Ceres solve of the driver's final leaves (the same linearisation: must agree to 1e-6 m without
// sparsification), against Ceres' nonlinear optimum of the same data, and against the ground truth; and
// every map's quality (building_quality.h): its excess chi2 over the converged optimum per estimated scalar
// and its rigidly aligned RMS, beside dead reckoning's.
// The Options struct is the experiment's whole configuration and is echoed into every result JSON.

#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "loopbench/treemap/backend.h"

namespace loopbench::treemap_building {

struct Options {
  std::uint64_t seed = 1;        // generated building (sim/building.h defaults)
  int laps = 1;                  // times the generated building's tour is driven (BuildingOptions::laps)
  bool corridors_first = false;  // the generated building's corridors first (BuildingOptions)
  std::string in;                // or a landmark file (g2o), in pose id order...
  std::string truth;  // ...with its ground truth (same vertices, true estimates); optional with --in
  std::string out_dir = "results/treemap_building";
  int window = 3;  // relinearised leaves (nrOfNonlinearLeaves)
  // The node factors' precision (TreemapOptions::storage).
  TreemapOptions::Storage storage = TreemapOptions::Storage::kDouble;
  double sparsification_distance = 4.0;  // m of path behind the robot (sparsified variant)
  int settle_steps = 1000;               // revisits variant: steps before a landmark is settled
  double join_factor = 1.0;              // TreemapOptions::join_factor; 0 turns the optimiser's joins off
  double rotate_joined = 0.0;            // Slam2DOptions::rotate_joined_threshold (rad); 0 off
  int rotate_max_leaves = 0;             // Slam2DOptions::rotate_max_leaves; 0 no cap
  int rotate_checks = 0;                 // Slam2DOptions::rotate_checks_per_step; 0 all
  // Variance of each component of the first pose's prior (the gauge; the 1 M test's 1e-4). Ceres holds
  // the first pose fixed instead.
  double first_pose_variance = 1e-4;
  // Each variant runs once instrumented (the tree's statistics after every step), then this many times
  // timed; the runs are deterministic, only the clock differs. Per-step times are per-step medians over the
  // timed runs, so that one preempted step does not become "the slowest step". 0: one run only, timed while
  // instrumented (the quick mode; the statistics walks then inflate the times a little).
  int repetitions = 3;
  // Gauss-Newton passes after the exact variant's run (reported apart from the incremental map).
  int exact_relinearizations = 2;
  int series_every = 1;  // keep every N-th step in the JSON series (and the last)
  // A landmark observed again after more than this many steps closes a large loop (the cost fits before
  // the first one). On the default building every gap from 150 to 1,000 gives the same first loop (step
  // 2,493); 100 already counts a room revisit (step 828).
  int loop_gap = 300;
  bool nonlinear_optimum = true;  // Ceres' optimum from every start (off: the comparisons are skipped)
  bool fit_cost_model = true;     // time this machine's QRs and fit the cost model (recorded, not used)
  bool write_maps = false;        // also write each variant's final estimate as <variant>.g2o
  // Video frames of each variant's growing map (experiments/map_snapshot.h) into frames_dir/<variant>/, drawn
  // during the instrumented run, outside Step() (so neither the results nor the timed runs change).
  std::string frames_dir;  // empty: no frames
  int frames_every = 100;  // a frame every N steps and after the last
  int frame_width = 1280, frame_height = 720;
  std::string plan;  // floor-plan JSON drawn under the frames of --in (the generated building has its own)
  std::vector<std::string> variants = {"exact", "default", "sparsified"};
  std::string command_line;

  bool IsValid(std::string* error) const;
};

nlohmann::json ToJson(const Options& options);

// Runs the chosen variants and writes out_dir/<variant>.json for each (exact, default, sparsified),
// out_dir/building.json (the world, Ceres' optimum, the maps' quality, the cost model) and
// out_dir/summary.md; returns summary.md's text.
std::string Run(const Options& options);

}  // namespace loopbench::treemap_building
