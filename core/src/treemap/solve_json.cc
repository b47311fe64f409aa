// JSON views of the treemap solve's options and summary (the CLI report's "options" and "summary").

#include <nlohmann/json.hpp>

#include "loopbench/report/json_fields.h"
#include "loopbench/treemap/solve.h"
#include "report/enum_names.h"

namespace loopbench {
namespace {

constexpr internal::EnumNames<TreemapSolveOptions::Marginalize, 3> kMarginalizeNames{
    {{TreemapSolveOptions::Marginalize::kYes, "yes"},
     {TreemapSolveOptions::Marginalize::kNo, "no"},
     {TreemapSolveOptions::Marginalize::kAuto, "auto"}}};

std::string_view ToString(TreemapSolveOptions::Marginalize m) {
  return internal::NameOf(kMarginalizeNames, m, "auto");
}

}  // namespace

LOOPBENCH_JSON_FIELDS(TreemapStats, leaves, nodes, height, largest_node, largest_passed, qr_count,
                      back_substitutions, worst_case_cost, list_updates, kl_runs, moves, joins, marginalized,
                      sparsified, splits_refused, memory_bytes, leaf_bytes, conditional_bytes, marginal_bytes,
                      bookkeeping_bytes, spare_capacity_bytes)

nlohmann::json ToJson(const TreemapStats& s) { return s; }

LOOPBENCH_JSON_FIELDS(TreemapCostModel, c0, c1, c2, c3, bookkeeping, bookkeeping_per_variable)
LOOPBENCH_JSON_FIELDS(Slam2DOptions, window, optimize, sparsify, sparsification_distance, keep_measurements,
                      relinearize_threshold, relinearize_error, relinearize_max_drift, relinearize_max_leaves,
                      relinearize_rounds, rotate_joined_threshold, rotate_max_leaves, rotate_checks_per_step,
                      filter_revisits, settle_steps)
LOOPBENCH_JSON_FIELDS(Slam2DStats, steps, poses, landmarks, links, observations, relinearizations,
                      drift_relinearizations, drift_checks, rotated_leaves, dropped_poses, sparsified_poses,
                      revisit_observations_dropped, revisit_links_dropped)
LOOPBENCH_JSON_FIELDS(Slam2DStepRecord, step, pose, level, leaves, estimated_variables, bookkeeping_seconds,
                      relinearize_seconds, update_seconds, estimate_seconds, height, largest_node,
                      memory_bytes, worst_case_cost)
LOOPBENCH_JSON_FIELDS(TreemapSummary, steps, pose_edges, observations, marginalize_poses, seconds,
                      step_seconds, final_estimate_seconds, relinearization_seconds, median_step_seconds,
                      slowest_step, slowest_step_seconds, initial_chi2, incremental_chi2,
                      relinearization_chi2, final_chi2, converged, dropped_poses, sparsified_poses, driver,
                      trace)

nlohmann::json ToJson(const Slam2DStats& s) { return s; }

nlohmann::json ToJson(const TreemapSolveOptions& o) {
  const Slam2DOptions& d = o.driver;
  const TreemapOptions& b = d.backend;
  nlohmann::json covariance = nlohmann::json::array();
  for (int r = 0; r < 3; ++r)
    covariance.push_back(
        {d.first_pose_covariance(r, 0), d.first_pose_covariance(r, 1), d.first_pose_covariance(r, 2)});
  nlohmann::json j = d;
  j.update({{"insertion", b.insertion == TreemapOptions::Insertion::kBalanced ? "balanced" : "new_root"},
            {"max_unsuccessful_moves", b.max_unsuccessful_moves},
            {"budget_factor", b.budget_factor},
            {"storage", b.storage == TreemapOptions::Storage::kFloat ? "float" : "double"},
            {"cost_model", b.cost},
            {"first_pose_covariance", covariance},
            {"marginalize_poses", ToString(o.marginalize)},
            {"step_estimate", d.step_estimate == Slam2DOptions::StepEstimate::kLevel ? "level" : "window"},
            {"final_relinearizations", o.final_relinearizations},
            {"convergence_tolerance", o.convergence_tolerance}});
  return j;
}

nlohmann::json ToJson(const TreemapSummary& s) {
  nlohmann::json j = s;
  for (std::size_t i = 0; i < s.trace.size(); ++i) j["trace"][i]["seconds"] = s.trace[i].total_seconds();
  j["engine"] = "treemap";
  j["backend"] = s.driver.backend;
  j["dropped_poses_note"] = "a dropped pose keeps the last estimate seen before it was dropped";
  return j;
}

}  // namespace loopbench
