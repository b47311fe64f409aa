#pragma once

// experiments/olson2006: Olson, Leonard & Teller, ICRA 2006, reproduced. (1) Gauss-Seidel, multi-level
// relaxation and SGD from the dead-reckoning estimate on the generated 3500-pose Manhattan world and on
// files given by path: chi2 against time and iteration, the time each needs to reach 10x, 2x and 1.1x chi2*
// (Ceres' optimum), position error against ground truth where it exists; optionally video frames of SGD on
// the generated world. (2) Poor initial estimates: Ceres
// from dead reckoning, SGD, and SGD followed by Ceres, on worlds with extra rotation noise and on files.
// The Options struct is the experiment's whole configuration and is echoed into every result JSON.

#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

namespace loopbench::olson2006 {

struct Options {
  int poses = 3500;                // generated Manhattan world
  std::uint64_t seed = 1;          // its seed
  std::vector<std::string> files;  // extra pose graphs for part (1), e.g. ../shared/data/input_M3500_g2o.g2o
  double seconds_per_engine = 20.0;  // time budget of each engine in part (1)
  int max_gauss_seidel_sweeps = 100000;
  int max_mlr_cycles = 2000;
  int max_sgd_iterations = 100000;
  std::vector<double> rotation_noise = {0.1, 0.2, 0.3};  // part (2): extra sigma_theta (rad)
  std::vector<std::string> poor_files;  // part (2) files, e.g. ../shared/data/input_INTEL_g2o.g2o
  int poor_sgd_iterations = 300;        // part (2): SGD passes before the Ceres polish
  int ceres_max_iterations = 200;       // Ceres from dead reckoning, and the polish
  int scale_poses = 0;                  // part (3), 0 to skip: SGD on a Manhattan world this large
  int scale_iterations = 3;             // part (3): SGD passes, for seconds per iteration
  // Which parts run: "compare" (1), "poor" (2), "scale" (3, with scale_poses). Each writes only its own
  // files; summary.md only when (1) and (2) both run.
  std::vector<std::string> parts = {"compare", "poor", "scale"};
  std::string out_dir = "results/olson2006";
  // Video frames of SGD on the generated world (ground truth drawn under it), or "" for none: see
  // plots/frames.h. Drawing costs wall time but not the engines' reported time.
  std::string frames_dir;
  int frames_every = 1;
  // Part (1) also polishes SGD's result with Ceres, and runs Ceres from the same start (both recorded).
  // generated = false: no generated world in parts (1) and (2) (files only); `tag` then names the
  // summary_<tag>.md and poor_initial_<tag>.json this run writes, so the full run's files stay.
  bool generated = true;
  std::string tag;
  // --state-space: instead of parts (1)-(3), the state-space study (state_space.cc) on the generated world
  // and `files`: each SGD state for state_space_seconds, then per-constraint cost on Manhattan worlds of
  // state_space_sizes poses (empty: skip).
  bool state_space = false;
  double state_space_seconds = 10.0;
  int state_space_max_iterations = 100000;
  std::vector<int> state_space_sizes = {500, 1000, 2000, 4000, 8000};
  int state_space_scaling_iterations = 3;
  std::string command_line;

  bool IsValid(std::string* error) const;
};

nlohmann::json ToJson(const Options& options);

// Runs the selected parts and writes out_dir/comparison_<name>.json (1), out_dir/poor_initial.json (2),
// out_dir/scale.json (3, with scale_poses) and out_dir/summary.md (with both (1) and (2)); returns the
// summary tables (Markdown) for stdout.
std::string Run(const Options& options);

// The state-space study: out_dir/state_space_<input>.json, state_space_scaling.json and
// state_space_summary.md; returns the summary (Markdown).
std::string RunStateSpace(const Options& options);

}  // namespace loopbench::olson2006
