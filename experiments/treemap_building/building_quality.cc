#include "building_quality.h"

#include <deque>
#include <nlohmann/json.hpp>
#include <string>

#include "analysis.h"
#include "loopbench/experiments/map_quality.h"

namespace loopbench::treemap_building {
namespace {

using nlohmann::json;

constexpr const char* kAfterPasses = "_after_relinearization_passes";

json RowOf(const json& table, const std::string& name) {
  for (const json& row : table["rows"])
    if (row.value("engine", "") == name) return row;
  return nullptr;
}

}  // namespace

json QualityBlock(const Input& in, const Reference& ref, std::vector<VariantResult>* results) {
  const bool has_truth = !in.true_poses.empty();
  const Problem2D truth = has_truth ? AtEstimates(in.problem, in.true_poses, in.true_landmarks) : Problem2D{};
  std::deque<Problem2D> full;  // the candidates point into it (a deque does not move its elements)
  std::vector<experiments::QualityCandidate> c;
  for (const VariantResult& r : *results) {
    const std::string name = r.record["variant"];
    const Problem2D* f = nullptr;
    if (r.keeps_poses) f = &full.emplace_back(AtEstimates(in.problem, r.poses, r.landmarks));
    c.push_back({name, r.landmarks, f});
    if (!r.relinearized_poses.empty()) {
      f = &full.emplace_back(AtEstimates(in.problem, r.relinearized_poses, r.relinearized_landmarks));
      c.push_back({name + kAfterPasses, r.relinearized_landmarks, f});
    }
  }
  if (ref.has_optimum) {
    const Problem2D* f =
        &full.emplace_back(AtEstimates(in.problem, ref.optimum_poses, ref.optimum_landmarks));
    c.push_back({"ceres_best_start", ref.optimum_landmarks, f});
  }
  std::vector<Vector2> dead_reckoning;
  for (const PointVertex& v : in.problem.points) dead_reckoning.push_back(v.estimate);
  c.push_back({"dead_reckoning", dead_reckoning, &in.problem});

  experiments::QualityOptions options;
  options.progress = "treemap_building";
  json table = experiments::QualityTable(in.problem, has_truth ? &truth : nullptr, c, options);
  table["note"] =
      "the optimum: Ceres to convergence from the lowest of the candidates (each map with its poses refitted "
      "to its landmarks, and the maps with every pose); landmarks_only: chi2 with every pose refitted to the "
      "map's landmarks, dof_L = 2 n - 3, landmark RMS after a rigid alignment; full: the map as estimated "
      "(only where every pose is), dof = 3 per free pose + 2 per landmark, pose and landmark positions";
  const json dr = RowOf(table, "dead_reckoning");
  for (VariantResult& r : *results) {
    const std::string name = r.record["variant"];
    r.record["quality"] = {{"optimum", table.value("optimum", json(nullptr))},
                           {"map", RowOf(table, name)},
                           {"after_relinearization_passes", RowOf(table, name + kAfterPasses)},
                           {"dead_reckoning", dr}};
  }
  return table;
}

}  // namespace loopbench::treemap_building
