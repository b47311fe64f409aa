#pragma once

// experiments/olson2007: Olson, Leonard & Teller's online SGD (RSS 2007) on a pose graph fed in pose order
// (--engine sgd-incremental, sgd/incremental.h), beside a batch Gauss-Newton solve of the data so far every k
// poses (online.h). At every `every`-th pose (and the last) each method's chi2 on the data so far is compared
// with that prefix problem's batch optimum (gn from sgd-incremental's estimate and from the previous optimum,
// run after the online runs, never inside a step); the step times are compared with each other and with
// treemap's pose-graph driver on the same file in interleaved runs. The Options struct is echoed into the
// result JSON.

#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "loopbench/model/problem2d.h"
#include "loopbench/sgd/incremental.h"

namespace loopbench::olson2007 {

struct Options {
  std::string file = "../shared/data/input_M3500_g2o.g2o";
  int every = 100;
  SgdIncrementalOptions sgd;
  std::vector<int> batch_every = {1, 10, 100, 250};  // k of each batch-every-k method (empty: none)
  int timing_runs = 3;  // interleaved runs of each method for the step times (0: one, and no treemap)
  std::string out_dir = "results/olson2007";
  std::string command_line;

  bool IsValid(std::string* error) const;
};

nlohmann::json ToJson(const Options& options);

// The data so far: the first n poses in id order (renumbered by rank, the first one fixed) and every edge
// between them.
Problem2D Prefix(const Problem2D& full, int n);

// Writes out_dir/<input stem>.json and out_dir/summary.md; returns the summary (Markdown). When the file is
// absent, returns a line saying it was skipped and writes nothing.
std::string Run(const Options& options);

}  // namespace loopbench::olson2007
