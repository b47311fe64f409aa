#pragma once

// experiments/complexity (issue 5, item 4): worlds of growing size, and per world
//   treemap  per-step CPU time (median, p90, slowest), the full estimate, engine memory, k;
//   EKF      per-step time (overall and over the last 10 % of steps, i.e. at the final n) and covariance
//            memory, while affordable (EkfRunOptions: a state-size cap and a CPU-time cap per world; once
//            one world hits a cap the larger ones are skipped);
//   CEKF     the compressed EKF's local steps and steps with a global update, storage, same budget rules;
//   Ceres    the batch solve time from dead reckoning, skipped once the previous world's time extrapolated
//            with exponent 1.5 exceeds ceres_max_seconds;
// then log-log least-squares fits y = a n^b (exponent b, R^2) of each series against n, and a table beside
// the seed's theoretical complexities; and on the worlds a batch solve can take, each engine's map against
// the ML optimum of the same data (loopbench/experiments/map_quality.h). Writes out_dir/complexity.json
// (with provenance) and out_dir/summary.md; returns summary.md's text.

#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "engines.h"
#include "loopbench/experiments/map_quality.h"

namespace loopbench::complexity {

struct Options {
  std::uint64_t seed = 1;          // the building's seed (sim/building.h)
  std::uint64_t million_seed = 2;  // the million tour's (MillionOptions' default, ACTIVATENOISE 2)
  // World specs (worlds.h), in order.
  std::vector<std::string> worlds = {"building:100", "building:200", "building:400", "building",
                                     "million:1x1",  "million:1x2",  "million:1x4",  "million:1x10",
                                     "million:1x40", "million:4x25", "million:4x100"};
  std::string out_dir = "results/complexity";
  TreemapRunOptions treemap;
  EkfRunOptions ekf;
  CekfRunOptions cekf;
  bool run_ekf = true;
  bool run_cekf = true;
  bool run_ceres = true;
  double ceres_max_seconds = 60;  // predicted from the previous world; skipped beyond
  int ceres_max_iterations = 500;
  // The quality column (map_quality.h): each engine's map against the ML optimum, on worlds a batch solve can
  // take.
  experiments::QualityOptions quality;
  bool run_quality = true;
  bool quick = false;  // echoed; --quick sets the worlds and budgets below
  std::string command_line;

  // The --quick preset: a few small worlds, well under a minute.
  static Options Quick();
  bool IsValid(std::string* error) const;
};

nlohmann::json ToJson(const Options& options);

// Log-log least squares over the points with x, y > 0.
struct PowerFit {
  double exponent = 0, coefficient = 0, r2 = 0;
  int points = 0;
};
PowerFit FitPower(const std::vector<double>& x, const std::vector<double>& y);

std::string Run(const Options& options);

}  // namespace loopbench::complexity
