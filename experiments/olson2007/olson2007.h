#pragma once

// experiments/olson2007: Olson, Leonard & Teller's online SGD (RSS 2007) on a pose graph fed in pose order
// (--engine sgd-incremental, sgd/incremental.h). At every `every`-th pose (and the last) the incremental
// estimate's chi2 on the data so far is compared with that prefix problem's batch optimum (gn, run after the
// incremental run, never inside a step); the step times are compared with treemap's pose-graph driver on the
// same file in interleaved runs. The Options struct is echoed into the result JSON.

#include <nlohmann/json_fwd.hpp>
#include <string>

#include "loopbench/sgd/incremental.h"

namespace loopbench::olson2007 {

struct Options {
  std::string file = "../shared/data/input_M3500_g2o.g2o";
  int every = 100;
  SgdIncrementalOptions sgd;
  int timing_runs = 3;  // interleaved runs of each engine for the step times (0: skip treemap)
  std::string out_dir = "results/olson2007";
  std::string command_line;

  bool IsValid(std::string* error) const;
};

nlohmann::json ToJson(const Options& options);

// Writes out_dir/<input stem>.json and out_dir/summary.md; returns the summary (Markdown). When the file is
// absent, returns a line saying it was skipped and writes nothing.
std::string Run(const Options& options);

}  // namespace loopbench::olson2007
