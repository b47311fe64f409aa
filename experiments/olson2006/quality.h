#pragma once

// experiments/olson2006: every map of the comparison judged against the converged optimum of the same data
// (model/quality.h): the excess chi2 over chi2* against the estimated scalars (3 per pose less the gauge
// pose's 3), and the RMS position distance after a rigid alignment to the optimum and, where there is one,
// to the truth. Each engine's map is judged at the equal-time budgets of the map panels (the last one is
// the whole budget, its final map), beside dead reckoning.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "loopbench/ceres/ground_truth.h"
#include "loopbench/model/iterative.h"
#include "loopbench/model/problem2d.h"

namespace loopbench::olson2006 {

// The panels' budgets (experiments/figures/olson_panels): a twentieth of the run's budget, rounded down to
// 1, 2 or 5 x 10^k s, then the whole budget. 20 s: {1, 20}.
std::vector<double> EqualTimeBudgets(double seconds_per_engine);

// Copies of an engine's estimate at the first trace row at or past each budget: the state a run with that
// budget would stop in (the engines are deterministic per iteration). A budget the run never reached (it
// stopped at an iteration cap) gets the final state.
class BudgetSnapshots {
 public:
  struct Snapshot {
    double budget_seconds = 0.0;
    TracePoint at;  // the trace row the map is from
    Problem2D map;
    bool taken = false;
  };
  // `problem`: the estimate the engine updates in place; it must outlive this object.
  BudgetSnapshots(const std::vector<double>& budgets, const Problem2D* problem);
  // Called with each trace row while *problem holds that row's estimate (StoppingRule::observer).
  void Observe(const TracePoint& row);
  // After the run, with its last row: fills every budget not yet reached.
  void Finish(const TracePoint& last);
  const std::vector<Snapshot>& snapshots() const { return snapshots_; }

 private:
  const Problem2D* problem_;
  std::vector<Snapshot> snapshots_;
};

// model/quality.h's measures of one snapshot (ToJson(MapQuality)) with budget_seconds, iteration, seconds.
nlohmann::json SnapshotQuality(const BudgetSnapshots::Snapshot& s, const Problem2D& optimum,
                               const Problem2D* truth);

// Whether chi2* is converged: Ceres' own verdict on the best start, and a further Ceres run from the
// optimum (up to max_iterations) that must not lower it by more than 1e-9 relative.
nlohmann::json OptimumCheck(const GroundTruthSummary& best_start, const Problem2D& optimum,
                            int max_iterations);

// The summary table (Markdown): one row per map of each input's quality block.
std::string QualityTableHeader();
std::string QualityTableRows(const std::string& input, const nlohmann::json& quality);

}  // namespace loopbench::olson2006
