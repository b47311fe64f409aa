// JSON views of the treemap solve's options and summary (the CLI report's "options" and "summary").

#include <nlohmann/json.hpp>

#include "loopbench/treemap/solve.h"

namespace loopbench {
namespace {

const char* ToString(TreemapSolveOptions::Marginalize m) {
  switch (m) {
    case TreemapSolveOptions::Marginalize::kYes:
      return "yes";
    case TreemapSolveOptions::Marginalize::kNo:
      return "no";
    case TreemapSolveOptions::Marginalize::kAuto:
      break;
  }
  return "auto";
}

}  // namespace

nlohmann::json ToJson(const TreemapStats& s) {
  return {{"leaves", s.leaves},
          {"nodes", s.nodes},
          {"height", s.height},
          {"largest_node", s.largest_node},
          {"largest_passed", s.largest_passed},
          {"qr_count", s.qr_count},
          {"back_substitutions", s.back_substitutions},
          {"worst_case_cost", s.worst_case_cost},
          {"list_updates", s.list_updates},
          {"kl_runs", s.kl_runs},
          {"moves", s.moves},
          {"joins", s.joins},
          {"marginalized", s.marginalized},
          {"sparsified", s.sparsified},
          {"splits_refused", s.splits_refused},
          {"memory_bytes", s.memory_bytes},
          {"leaf_bytes", s.leaf_bytes},
          {"conditional_bytes", s.conditional_bytes},
          {"marginal_bytes", s.marginal_bytes},
          {"bookkeeping_bytes", s.bookkeeping_bytes},
          {"spare_capacity_bytes", s.spare_capacity_bytes}};
}

nlohmann::json ToJson(const TreemapSolveOptions& o) {
  const Slam2DOptions& d = o.driver;
  const TreemapCostModel& c = d.backend.cost;
  nlohmann::json covariance = nlohmann::json::array();
  for (int r = 0; r < 3; ++r)
    covariance.push_back(
        {d.first_pose_covariance(r, 0), d.first_pose_covariance(r, 1), d.first_pose_covariance(r, 2)});
  return {
      {"window", d.window},
      {"optimize", d.optimize},
      {"insertion", d.backend.insertion == TreemapOptions::Insertion::kBalanced ? "balanced" : "new_root"},
      {"max_unsuccessful_moves", d.backend.max_unsuccessful_moves},
      {"budget_factor", d.backend.budget_factor},
      {"storage", d.backend.storage == TreemapOptions::Storage::kFloat ? "float" : "double"},
      {"cost_model",
       {{"c0", c.c0},
        {"c1", c.c1},
        {"c2", c.c2},
        {"c3", c.c3},
        {"bookkeeping", c.bookkeeping},
        {"bookkeeping_per_variable", c.bookkeeping_per_variable}}},
      {"first_pose_covariance", covariance},
      {"marginalize_poses", ToString(o.marginalize)},
      {"sparsify", d.sparsify},
      {"sparsification_distance", d.sparsification_distance},
      {"step_estimate", d.step_estimate == Slam2DOptions::StepEstimate::kLevel ? "level" : "window"},
      {"keep_measurements", d.keep_measurements},
      {"relinearize_threshold", d.relinearize_threshold},
      {"relinearize_error", d.relinearize_error},
      {"relinearize_max_drift", d.relinearize_max_drift},
      {"relinearize_max_leaves", d.relinearize_max_leaves},
      {"relinearize_rounds", d.relinearize_rounds},
      {"rotate_joined_threshold", d.rotate_joined_threshold},
      {"rotate_max_leaves", d.rotate_max_leaves},
      {"rotate_checks_per_step", d.rotate_checks_per_step},
      {"final_relinearizations", o.final_relinearizations},
      {"convergence_tolerance", o.convergence_tolerance}};
}

nlohmann::json ToJson(const TreemapSummary& s) {
  nlohmann::json trace = nlohmann::json::array();
  for (const Slam2DStepRecord& r : s.trace) {
    trace.push_back({{"step", r.step},
                     {"pose", r.pose},
                     {"level", r.level},
                     {"leaves", r.leaves},
                     {"estimated_variables", r.estimated_variables},
                     {"seconds", r.total_seconds()},
                     {"bookkeeping_seconds", r.bookkeeping_seconds},
                     {"relinearize_seconds", r.relinearize_seconds},
                     {"update_seconds", r.update_seconds},
                     {"estimate_seconds", r.estimate_seconds},
                     {"height", r.height},
                     {"largest_node", r.largest_node},
                     {"memory_bytes", r.memory_bytes},
                     {"worst_case_cost", r.worst_case_cost}});
  }
  const Slam2DStats& d = s.driver;
  return {{"engine", "treemap"},
          {"steps", s.steps},
          {"pose_edges", s.pose_edges},
          {"observations", s.observations},
          {"marginalize_poses", s.marginalize_poses},
          {"seconds", s.seconds},
          {"step_seconds", s.step_seconds},
          {"final_estimate_seconds", s.final_estimate_seconds},
          {"relinearization_seconds", s.relinearization_seconds},
          {"median_step_seconds", s.median_step_seconds},
          {"slowest_step", s.slowest_step},
          {"slowest_step_seconds", s.slowest_step_seconds},
          {"initial_chi2", s.initial_chi2},
          {"incremental_chi2", s.incremental_chi2},
          {"relinearization_chi2", s.relinearization_chi2},
          {"final_chi2", s.final_chi2},
          {"converged", s.converged},
          {"dropped_poses", s.dropped_poses},
          {"dropped_poses_note", "a dropped pose keeps the last estimate seen before it was dropped"},
          {"sparsified_poses", s.sparsified_poses},
          {"driver",
           {{"poses", d.poses},
            {"landmarks", d.landmarks},
            {"links", d.links},
            {"observations", d.observations},
            {"relinearizations", d.relinearizations},
            {"drift_relinearizations", d.drift_relinearizations},
            {"drift_checks", d.drift_checks},
            {"rotated_leaves", d.rotated_leaves}}},
          {"backend", ToJson(d.backend)},
          {"trace", trace}};
}

}  // namespace loopbench
