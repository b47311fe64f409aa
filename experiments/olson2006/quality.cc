#include "quality.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "loopbench/model/chi2.h"
#include "loopbench/model/initialise.h"
#include "loopbench/model/quality.h"

namespace loopbench::olson2006 {
namespace {

using nlohmann::json;

std::string Cell(const json& value, const char* format) {
  if (!value.is_number()) return "—";
  char text[64];
  std::snprintf(text, sizeof text, format, value.get<double>());
  return text;
}

// "| input | map | budget | iteration (s) | chi2 | Delta chi2 | per dof | to optimum | to truth |".
std::string Row(const std::string& input, const std::string& map, const std::string& budget,
                const std::string& when, const json& q) {
  std::ostringstream row;
  row << "| " << input << " | " << map << " | " << budget << " | " << when << " | " << Cell(q["chi2"], "%.6g")
      << " | " << Cell(q["delta_chi2"], "%.4g") << " | " << Cell(q["delta_chi2_per_dof"], "%.3g") << " | "
      << Cell(q["rms_to_optimum_m"], "%.3g") << " | " << Cell(q["rms_to_truth_m"], "%.3g") << " |\n";
  return row.str();
}

}  // namespace

std::vector<double> EqualTimeBudgets(double seconds_per_engine) {
  const double twentieth = seconds_per_engine / 20.0;
  double step = 0.0;  // the largest 1, 2 or 5 x 10^k not above a twentieth (with a margin for rounding)
  for (int exponent = static_cast<int>(std::floor(std::log10(twentieth))) - 1;; ++exponent) {
    bool above = false;
    for (double mantissa : {1.0, 2.0, 5.0}) {
      const double candidate = mantissa * std::pow(10.0, exponent);
      if (candidate > twentieth * (1 + 1e-9)) {
        above = true;
        break;
      }
      step = candidate;
    }
    if (above) break;
  }
  return {step, seconds_per_engine};
}

BudgetSnapshots::BudgetSnapshots(const std::vector<double>& budgets, const Problem2D* problem)
    : problem_(problem) {
  for (double b : budgets) snapshots_.push_back({b, {}, {}, false});
}

void BudgetSnapshots::Observe(const TracePoint& row) {
  for (Snapshot& s : snapshots_)
    if (!s.taken && row.seconds >= s.budget_seconds) s = {s.budget_seconds, row, *problem_, true};
}

void BudgetSnapshots::Finish(const TracePoint& last) {
  for (Snapshot& s : snapshots_)
    if (!s.taken) s = {s.budget_seconds, last, *problem_, true};
}

json SnapshotQuality(const BudgetSnapshots::Snapshot& s, const Problem2D& optimum, const Problem2D* truth) {
  json q = ToJson(CompareToOptimum(s.map, optimum, truth));
  q["budget_seconds"] = s.budget_seconds;
  q["iteration"] = s.at.iteration;
  q["seconds"] = s.at.seconds;
  return q;
}

json OptimumCheck(const GroundTruthSummary& best_start, const Problem2D& optimum, int max_iterations) {
  Problem2D again = optimum;
  GroundTruthOptions g;
  g.max_iterations = max_iterations;
  const GroundTruthRun rerun = SolveGroundTruth(g, &again).best();
  const GroundTruthRun& best = best_start.best();
  const double chi2_star = Chi2(optimum), drop = chi2_star - rerun.final_chi2;
  return {
      {"chi2_star", chi2_star},
      {"best_start", std::string(ToString(best.initialisation))},
      {"ceres_converged", best.converged},
      {"termination", best.termination},
      {"iterations", best.iterations},
      {"distinct_minima", best_start.distinct_minima},
      {"rerun_from_optimum",
       {{"final_chi2", rerun.final_chi2}, {"iterations", rerun.iterations}, {"converged", rerun.converged}}},
      {"rerun_drop", drop},
      {"converged", best.converged && drop <= 1e-9 * chi2_star}};
}

std::string QualityTableHeader() {
  return "| input | map | budget | iteration (s) | chi2 | Delta chi2 | Delta chi2 / dof | RMS to optimum (m) "
         "| RMS to truth (m) |\n|---|---|---|---|---|---|---|---|---|\n";
}

std::string QualityTableRows(const std::string& input, const json& quality) {
  std::string rows = Row(input, "dead reckoning", "", "start", quality["dead_reckoning"]);
  for (const char* engine : {"gauss-seidel", "mlr", "sgd"})
    for (const json& q : quality["engines"][engine])
      rows += Row(input, engine, Cell(q["budget_seconds"], "%g s"),
                  std::to_string(q["iteration"].get<int>()) + " (" + Cell(q["seconds"], "%.3g") + ")", q);
  rows += Row(input, "sgd then ceres", "", "", quality["sgd_then_ceres"]);
  rows += Row(input, "ceres from the start", "", "", quality["ceres_from_start"]);
  const json& o = quality["optimum"];
  json star = {{"chi2", o["chi2_star"]},
               {"delta_chi2", 0.0},
               {"delta_chi2_per_dof", 0.0},
               {"rms_to_optimum_m", 0.0},
               {"rms_to_truth_m", o["rms_to_truth_m"]}};
  return rows +
         Row(input,
             std::string("optimum (") + (o["converged"].get<bool>() ? "converged" : "NOT converged") + ")",
             "", o["best_start"].get<std::string>() + " start", star);
}

}  // namespace loopbench::olson2006
