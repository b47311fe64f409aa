#include "summary.h"

#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>
#include <utility>

#include "loopbench/experiments/run_support.h"

namespace loopbench::treemap_building {
namespace {

using nlohmann::json;

std::string Number(const json& v, const char* format) {
  if (v.is_null()) return "—";
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  char text[64];
  std::snprintf(text, sizeof(text), format, v.get<double>());
  return text;
}

// The quality block (building.json "quality"): one row per map, both measures.
void QualitySection(const json& quality, std::ostringstream& md) {
  if (!quality.contains("optimum")) return;
  const json& opt = quality["optimum"];
  md << "\n## Map quality against the converged optimum\n\n"
     << "χ²* = " << Number(opt["chi2_star"], "%.4f") << " (Ceres to convergence from "
     << opt["start"].get<std::string>() << ", converged: " << Number(opt["converged"], "") << "). "
     << "Δχ² = χ² − χ²* against dof, the estimated scalars (a sample from the posterior sits about dof "
        "above χ²*). Landmarks: every pose refitted to the map's landmarks, dof_L = 2 n − 3, landmark RMS "
        "after a rigid alignment. Every pose: the map as estimated (maps that keep every pose), pose and "
        "landmark positions.\n\n"
     << "| map | Δχ², landmarks | Δχ²/dof_L | RMS to optimum (m) | RMS to truth (m) | Δχ², every pose | "
        "Δχ²/dof | RMS to optimum (m) | RMS to truth (m) |\n"
     << "|---|---|---|---|---|---|---|---|---|\n";
  for (const json& row : quality["rows"]) {
    if (!row.contains("landmarks_only")) continue;
    md << "| " << row["engine"].get<std::string>();
    for (const char* measure : {"landmarks_only", "full"}) {
      const json& q = row[measure];
      const auto at = [&](const char* key) { return q.is_null() ? json(nullptr) : q[key]; };
      md << " | " << Number(at("delta_chi2"), "%.4g") << " | " << Number(at("delta_chi2_per_dof"), "%.3g")
         << " | " << Number(at("rms_to_optimum_m"), "%.3g") << " | " << Number(at("rms_to_truth_m"), "%.3g");
    }
    md << " |\n";
  }
  for (const json& row : quality["rows"]) {
    if (row.value("engine", "") != "dead_reckoning" || !row["full"].is_object()) continue;
    md << "\ndof_L = " << row["landmarks_only"]["dof"].get<int>()
       << ", dof = " << row["full"]["dof"].get<int>() << ".\n";
  }
}

}  // namespace

std::string SummaryMarkdown(const json& building, const std::vector<json>& variants) {
  std::ostringstream md;
  md << "# Treemap on the building (" << building["input"].get<std::string>() << ")\n\n"
     << "Written by experiments/treemap_building; numbers from building.json and "
        "{exact,default,sparsified,revisits}.json "
        "in this directory.\n\n";
  md << "| | seed (DLR, slides) |";
  for (const json& v : variants) md << " " << v["variant"].get<std::string>() << " |";
  md << "\n|---|---|";
  for (size_t i = 0; i < variants.size(); ++i) md << "---|";
  md << "\n";
  const json& seed = building["seed_numbers"];
  const json& counts = building["counts"];
  auto world_row = [&](const char* label, const char* key) {
    md << "| " << label << " | " << seed[key].dump() << " |";
    for (size_t i = 0; i < variants.size(); ++i) md << " " << counts[key].dump() << " |";
    md << "\n";
  };
  world_row("n (landmarks)", "n_landmarks");
  world_row("m (measurement rows, 2 per observation)", "m_measurement_rows");
  world_row("p (steps)", "p_steps");
  struct Row {
    const char* label;
    const char* pointer;
    const char* format;
    double scale;
    const char* contrast = nullptr;  // shown in brackets after the value, same format
  };
  const Row rows[] = {
      {"k: largest node (max over steps)", "/tree/k_largest_node_max_over_steps", "%.0f", 1},
      {"largest passed list (max over steps)", "/tree/k_largest_passed_max_over_steps", "%.0f", 1},
      {"tree height, final", "/tree/final/height", "%.0f", 1},
      {"leaves, final", "/tree/final/leaves", "%.0f", 1},
      {"poses dropped (marginalised or sparsified)", "/driver/dropped_poses", "%.0f", 1},
      {"poses sparsified", "/driver/sparsified_poses", "%.0f", 1},
      {"median step, CPU (ms)", "/totals/median_step_ms", "%.3f", 1},
      {"p99 step, CPU (ms)", "/totals/p99_step_ms", "%.3f", 1},
      {"slowest step, CPU (ms)", "/totals/slowest_step_ms", "%.3f", 1},
      {"slowest step index", "/totals/slowest_step", "%.0f", 1},
      {"median step, wall (ms)", "/totals/median_step_ms_wall", "%.3f", 1},
      {"slowest step, wall (ms)", "/totals/slowest_step_ms_wall", "%.3f", 1},
      {"all steps, CPU (s)", "/totals/steps_seconds", "%.3f", 1},
      {"full estimate (ms)", "/totals/full_estimate_ms", "%.3f", 1},
      {"engine memory, final (MB)", "/memory/final_bytes", "%.2f", 1e-6},
      {"engine bytes per landmark", "/memory/bytes_per_landmark_final", "%.0f", 1},
      {"modelled worst-case cost, final (us)", "/tree/final/worst_case_cost", "%.1f", 1e6},
      {"  same at step 3300 (us)", "/worst_case_cost_growth/worst_us_at_late_step", "%.1f", 1},
      {"worst-case cost fit b in a + b ln(step) (us)", "/worst_case_cost_growth/log_fit/b_us", "%.2f", 1},
      {"  R^2 of that fit (linear fit's R^2)", "/worst_case_cost_growth/log_fit/r2", "%.3f", 1,
       "/worst_case_cost_growth/linear_fit_for_contrast/r2"},
      {"worst-case cost ratio step 3300 / step 330", "/worst_case_cost_growth/ratio_late_over_330", "%.2f",
       1},
      {"first large loop closes at step (--loop-gap)",
       "/worst_case_cost_growth/before_first_loop/first_loop_step", "%.0f", 1},
      {"  before it: R^2 of a + b ln(step) (linear fit's R^2)",
       "/worst_case_cost_growth/before_first_loop/log_fit/r2", "%.3f", 1,
       "/worst_case_cost_growth/before_first_loop/linear_fit_for_contrast/r2"},
      {"  before it: b (us)", "/worst_case_cost_growth/before_first_loop/log_fit/b_us", "%.2f", 1},
      {"  before it: exponent of a step^b fit (R^2 of the logs)",
       "/worst_case_cost_growth/before_first_loop/power_fit_for_contrast/exponent", "%.3f", 1,
       "/worst_case_cost_growth/before_first_loop/power_fit_for_contrast/r2_of_logs"},
      {"  k just before it (largest before it)",
       "/worst_case_cost_growth/before_first_loop/k_before_first_loop", "%.0f", 1,
       "/worst_case_cost_growth/before_first_loop/k_max_before_first_loop"},
      {"  k at the end", "/worst_case_cost_growth/before_first_loop/k_final", "%.0f", 1},
      {"max abs difference to Ceres on the same leaves, landmarks (m)",
       "/accuracy/linear_check/max_abs_landmark_m", "%.2e", 1},
      {"  same, kept poses (m)", "/accuracy/linear_check/max_abs_kept_pose_m", "%.2e", 1},
      {"RMS landmark vs Ceres optimum (mm)", "/accuracy/vs_ceres_optimum/landmarks/rms_m", "%.3f", 1e3},
      {"  same after rigid alignment (mm)",
       "/accuracy/vs_ceres_optimum/landmarks_after_rigid_alignment/rms_m", "%.3f", 1e3},
      {"RMS kept-pose position vs Ceres optimum (mm)", "/accuracy/vs_ceres_optimum/pose_positions/rms_m",
       "%.3f", 1e3},
      {"RMS heading of the linearisation points vs optimum (rad)",
       "/accuracy/linearization_points_vs_ceres_optimum/heading_rms_rad", "%.3f", 1},
      {"chi2 / chi2* (dropped poses stale)", "/accuracy/vs_ceres_optimum/chi2_over_chi2_star", "%.5f", 1},
      {"chi2 given the landmarks / chi2*", "/accuracy/vs_ceres_optimum/chi2_given_landmarks_over_chi2_star",
       "%.6f", 1},
      {"RMS landmark error vs truth (mm)", "/accuracy/vs_ground_truth/landmarks/rms_m", "%.2f", 1e3},
      {"RMS pose position error vs truth (mm)", "/accuracy/vs_ground_truth/pose_positions/rms_m", "%.2f",
       1e3},
  };
  for (const Row& row : rows) {
    md << "| " << row.label << " | ";
    md << (std::string(row.pointer) == "/tree/k_largest_node_max_over_steps" ? "≈ 16" : "") << " |";
    for (const json& v : variants) {
      json value = experiments::JsonAt(v, row.pointer);
      if (value.is_number() && row.scale != 1) value = value.get<double>() * row.scale;
      std::string cell = Number(value, row.format);
      if (row.contrast != nullptr)
        cell += " (" + Number(experiments::JsonAt(v, row.contrast), row.format) + ")";
      md << " " << cell << " |";
    }
    md << "\n";
  }
  for (const json& v : variants) {
    const json& laps = experiments::JsonAt(v, "/worst_case_cost_by_lap/laps");
    if (!laps.is_array() || laps.size() < 2) continue;
    const json& second = laps[1];
    md << "\nPer lap, " << v["variant"].get<std::string>()
       << " (k and height: max over the lap; leaves at its end; ratios against lap 2):\n\n"
       << "| lap | leaves | ratio | k | ratio | median worst-case cost (us) | ratio | max (us) | height |\n"
       << "|---|---|---|---|---|---|---|---|---|\n";
    auto ratio = [&](const json& l, const char* key) {
      return Number(l[key].get<double>() / second[key].get<double>(), "%.2f");
    };
    for (const json& l : laps) {
      md << "| " << l["lap"].get<int>() << " | " << l["leaves_at_end"].get<int>() << " | "
         << ratio(l, "leaves_at_end") << " | " << l["largest_node_max"].get<int>() << " | "
         << ratio(l, "largest_node_max") << " | " << Number(l["worst_median_us"], "%.0f") << " | "
         << ratio(l, "worst_median_us") << " | " << Number(l["worst_max_us"], "%.0f") << " | "
         << l["height_max"].get<int>() << " |\n";
    }
    const json& after = experiments::JsonAt(v, "/worst_case_cost_by_lap/after_first_lap");
    md << "\nLaps 2 on: last lap's median / second's "
       << Number(after["median_ratio_last_lap_over_second"], "%.2f") << " (ln ratio "
       << Number(after["log_ratio_for_reference"], "%.2f") << ", steps ratio "
       << Number(after["steps_ratio"], "%.2f") << ").\n";
  }
  for (const json& v : variants) {
    const json& bins = experiments::JsonAt(v, "/worst_case_cost_growth/by_half_decade_of_steps");
    if (!bins.is_array() || bins.empty()) continue;
    md << "\nWorst-case cost by half-decade of steps, " << v["variant"].get<std::string>()
       << " (medians of the cost, of the worst path in units of c(k), of k and of the height):";
    for (const json& b : bins) {
      md << (&b == &bins.front() ? " " : "; ") << Number(b["from_step"], "%.0f") << "-"
         << Number(b["to_step"], "%.0f") << ": " << Number(b["median_us"], "%.0f") << " us, "
         << Number(b["path_in_units_of_c_k_median"], "%.2f") << " x c(k), k " << Number(b["k_median"], "%.0f")
         << ", h " << Number(b["height_median"], "%.0f");
    }
    md << ".\n";
  }
  md << "\nCeres' optimum (chi2* = " << Number(experiments::JsonAt(building, "/chi2_star"), "%.4f")
     << ", best of four starts) against the truth: RMS landmark error "
     << Number(experiments::JsonAt(building, "/ceres_optimum_vs_ground_truth/landmarks/rms_m"), "%.5f")
     << " m, RMS pose position "
     << Number(experiments::JsonAt(building, "/ceres_optimum_vs_ground_truth/pose_positions/rms_m"), "%.5f")
     << " m. Dead reckoning: "
     << Number(experiments::JsonAt(building, "/input_vs_ground_truth/landmarks/rms_m"), "%.3f") << " m / "
     << Number(experiments::JsonAt(building, "/input_vs_ground_truth/pose_positions/rms_m"), "%.3f")
     << " m.\n";
  const auto find = [&](const char* name) -> const json& {
    static const json null;
    for (const json& v : variants)
      if (v["variant"] == name) return v;
    return null;
  };
  const std::pair<const char*, const char*> losses[] = {
      {"sparsified", "Sparsification's loss"},
      {"revisits", "Sparsification's and the revisit filter's loss"}};
  for (const auto& [name, what] : losses) {
    const json& loss = experiments::JsonAt(find(name), "/accuracy/loss_vs_default");
    if (loss.is_null()) continue;
    md << "\n"
       << what << " against the default map: RMS landmark difference "
       << Number(experiments::JsonAt(loss, "/landmarks_vs_default/rms_m"), "%.5f") << " m (max "
       << Number(experiments::JsonAt(loss, "/landmarks_vs_default/max_m"), "%.5f")
       << " m); chi2 given the landmarks +"
       << Number(experiments::JsonAt(loss, "/chi2_given_landmarks_increase"), "%.3f") << " ("
       << Number(experiments::JsonAt(loss, "/chi2_given_landmarks_relative_increase"), "%.2e")
       << " relative).\n";
  }
  const json& passes = experiments::JsonAt(find("exact"), "/accuracy/after_relinearization_passes");
  if (passes.is_array()) {
    for (const json& p : passes) {
      md << "\nExact map after " << p["pass"].get<int>() << " Gauss-Newton pass(es): chi2 "
         << Number(p["chi2"], "%.6f") << ", RMS landmark vs Ceres' optimum "
         << Number(experiments::JsonAt(p, "/vs_ceres_optimum/landmarks/rms_m"), "%.2e") << " m, poses "
         << Number(experiments::JsonAt(p, "/vs_ceres_optimum/pose_positions/rms_m"), "%.2e") << " m.";
    }
    md << "\n";
  }
  QualitySection(experiments::JsonAt(building, "/quality"), md);
  return md.str();
}

}  // namespace loopbench::treemap_building
