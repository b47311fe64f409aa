#include "analysis.h"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <unordered_map>
#include <utility>

#include "loopbench/ceres/ground_truth.h"
#include "loopbench/ceres/linear_solve.h"
#include "loopbench/experiments/run_support.h"
#include "loopbench/geometry/angles.h"
#include "loopbench/model/chi2.h"
#include "loopbench/model/quality.h"

namespace loopbench::treemap_building {
namespace {

using nlohmann::json;

// Fewer digits in the JSON (times are noisy far above a nanosecond): the double nearest to x rounded to
// `digits` decimals, which prints short.
double Round(double x, int digits) {
  const double scale = std::pow(10.0, digits);
  return std::round(x * scale) / scale;
}

struct Accumulator {
  double sum = 0, max = 0;
  int count = 0;
  void Add(double squared) {
    sum += squared;
    max = std::max(max, std::sqrt(squared));
    ++count;
  }
  Difference Result() const { return {count ? std::sqrt(sum / count) : 0.0, max, count}; }
};

bool Finite(const Vector2& v) { return std::isfinite(v.x()) && std::isfinite(v.y()); }

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// The row at `step`, or the last one when the run is shorter.
const Slam2DStepRecord& At(const std::vector<Slam2DStepRecord>& trace, size_t step) {
  return trace[std::min(step, trace.size() - 1)];
}

}  // namespace

LineFit FitLine(const std::vector<double>& f, const std::vector<double>& y) {
  const double n = static_cast<double>(f.size());
  double sf = 0, sy = 0, sff = 0, sfy = 0;
  for (size_t i = 0; i < f.size(); ++i) sf += f[i], sy += y[i], sff += f[i] * f[i], sfy += f[i] * y[i];
  LineFit fit;
  const double det = n * sff - sf * sf;
  if (f.size() < 2 || det == 0) return fit;
  fit.b = (n * sfy - sf * sy) / det;
  fit.a = (sy - fit.b * sf) / n;
  double ss_res = 0, ss_tot = 0;
  for (size_t i = 0; i < f.size(); ++i) {
    ss_res += std::pow(y[i] - fit.a - fit.b * f[i], 2);
    ss_tot += std::pow(y[i] - sy / n, 2);
  }
  fit.r2 = ss_tot > 0 ? 1.0 - ss_res / ss_tot : 1.0;
  return fit;
}

Difference PointDifference(const std::vector<Vector2>& estimate, const std::vector<Vector2>& reference) {
  Accumulator acc;
  for (size_t i = 0; i < std::min(estimate.size(), reference.size()); ++i) {
    if (Finite(estimate[i]) && Finite(reference[i])) acc.Add((estimate[i] - reference[i]).squaredNorm());
  }
  return acc.Result();
}

Difference PositionDifference(const std::vector<SE2>& estimate, const std::vector<SE2>& reference,
                              const std::vector<char>& use) {
  Accumulator acc;
  for (size_t i = 0; i < std::min(estimate.size(), reference.size()); ++i) {
    if (!use.empty() && !use[i]) continue;
    acc.Add((estimate[i].translation() - reference[i].translation()).squaredNorm());
  }
  return acc.Result();
}

Difference AlignedPointDifference(const std::vector<Vector2>& estimate,
                                  const std::vector<Vector2>& reference) {
  std::vector<Vector2> e, r;
  for (size_t i = 0; i < std::min(estimate.size(), reference.size()); ++i) {
    if (Finite(estimate[i]) && Finite(reference[i])) e.push_back(estimate[i]), r.push_back(reference[i]);
  }
  if (e.empty()) return {};
  const SE2 motion = RigidAlignment(e, r);
  std::vector<Vector2> moved;
  for (const Vector2& p : e) moved.push_back(TransformPoint(motion, p));
  return PointDifference(moved, r);
}

json ToJson(const Difference& d) { return {{"rms_m", d.rms}, {"max_m", d.max}, {"count", d.count}}; }

double Chi2GivenLandmarks(const Problem2D& problem, const std::vector<SE2>& poses,
                          const std::vector<Vector2>& landmarks) {
  Problem2D p = problem;
  for (size_t i = 0; i < p.poses.size(); ++i) p.poses[i].estimate = poses[i];
  p.fixed_poses.clear();
  p.fixed_points.clear();
  for (size_t j = 0; j < p.points.size(); ++j) {
    if (!Finite(landmarks[j])) return -1.0;
    p.points[j].estimate = landmarks[j];
    p.fixed_points.push_back(static_cast<int>(j));
  }
  GroundTruthOptions options;
  options.max_iterations = 100;
  return SolveGroundTruth(options, &p).best().final_chi2;
}

std::vector<Slam2DStepRecord> MedianTrace(const std::vector<std::vector<Slam2DStepRecord>>& runs) {
  std::vector<Slam2DStepRecord> out = runs.front();
  for (size_t k = 0; k < out.size(); ++k) {
    auto median = [&](double Slam2DStepRecord::*field) {
      std::vector<double> v;
      for (const auto& run : runs) v.push_back(run[k].*field);
      return Median(v);
    };
    out[k].bookkeeping_seconds = median(&Slam2DStepRecord::bookkeeping_seconds);
    out[k].relinearize_seconds = median(&Slam2DStepRecord::relinearize_seconds);
    out[k].update_seconds = median(&Slam2DStepRecord::update_seconds);
    out[k].estimate_seconds = median(&Slam2DStepRecord::estimate_seconds);
  }
  return out;
}

json SeriesJson(const std::vector<Slam2DStepRecord>& trace, const std::vector<StepExtra>& extra, int every) {
  json s;
  s["every"] = every;
  s["units"] =
      "times and worst_case_cost in microseconds (worst_case_cost is the cost model's), memory in "
      "bytes";
  json step = json::array(), total = json::array(), book = json::array(), relin = json::array(),
       update = json::array(), estimate = json::array(), height = json::array(), node = json::array(),
       worst = json::array(), leaves = json::array(), memory = json::array(), seen = json::array(),
       estimated = json::array(), cpu = json::array(), passed = json::array(), qr = json::array(),
       lists = json::array();
  for (size_t k = 0; k < trace.size(); ++k) {
    if (k % static_cast<size_t>(every) != 0 && k + 1 != trace.size()) continue;
    const Slam2DStepRecord& r = trace[k];
    step.push_back(r.step);
    cpu.push_back(Round(1e6 * extra[k].cpu_seconds, 2));
    total.push_back(Round(1e6 * r.total_seconds(), 2));
    book.push_back(Round(1e6 * r.bookkeeping_seconds, 2));
    relin.push_back(Round(1e6 * r.relinearize_seconds, 2));
    update.push_back(Round(1e6 * r.update_seconds, 2));
    estimate.push_back(Round(1e6 * r.estimate_seconds, 2));
    height.push_back(r.height);
    node.push_back(r.largest_node);
    worst.push_back(Round(1e6 * r.worst_case_cost, 3));
    leaves.push_back(r.leaves);
    memory.push_back(r.memory_bytes);
    seen.push_back(extra[k].landmarks_seen);
    estimated.push_back(r.estimated_variables);
    passed.push_back(extra[k].largest_passed);
    qr.push_back(extra[k].qr);
    lists.push_back(extra[k].list_updates);
  }
  s["step"] = step;
  s["cpu_us"] = cpu;
  s["total_us"] = total;
  s["bookkeeping_us"] = book;
  s["relinearize_us"] = relin;
  s["update_us"] = update;
  s["estimate_us"] = estimate;
  s["height"] = height;
  s["largest_node"] = node;
  s["worst_case_cost_us"] = worst;
  s["leaves"] = leaves;
  s["memory_bytes"] = memory;
  s["landmarks_seen"] = seen;
  s["estimated_variables"] = estimated;
  s["largest_passed"] = passed;
  s["qr_per_step"] = qr;
  s["list_updates_per_step"] = lists;
  return s;
}

int FirstLoopClosure(const std::vector<Step>& steps, int gap) {
  std::unordered_map<int, int> last_seen;  // landmark -> last step observing it
  for (size_t k = 0; k < steps.size(); ++k) {
    const int step = static_cast<int>(k);
    for (const Observation& o : steps[k].observations) {
      const auto [it, inserted] = last_seen.try_emplace(o.point, step);
      if (!inserted && step - it->second > gap) return step;
      it->second = step;
    }
  }
  return -1;
}

namespace {

// The fits of the cost over steps [10, end): a + b ln(step), and a straight line and a power law (a fit of
// the logs) for contrast. Null with fewer than 3 steps.
json CostFits(const std::vector<Slam2DStepRecord>& trace, int end) {
  // From step 10 on: the first few steps are a handful of leaves, where the tree has no shape yet.
  std::vector<double> log_step, step, cost, log_cost;
  for (const Slam2DStepRecord& r : trace) {
    if (r.step < 10 || r.step >= end || !(r.worst_case_cost > 0)) continue;
    log_step.push_back(std::log(static_cast<double>(r.step)));
    step.push_back(r.step);
    cost.push_back(1e6 * r.worst_case_cost);
    log_cost.push_back(std::log(cost.back()));
  }
  if (cost.size() < 3) return nullptr;
  const LineFit log_fit = FitLine(log_step, cost), linear_fit = FitLine(step, cost);
  const LineFit power_fit = FitLine(log_step, log_cost);
  return {{"steps_fitted", cost.size()},
          {"log_fit", {{"a_us", log_fit.a}, {"b_us", log_fit.b}, {"r2", log_fit.r2}}},
          {"linear_fit_for_contrast",
           {{"a_us", linear_fit.a}, {"b_us_per_step", linear_fit.b}, {"r2", linear_fit.r2}}},
          {"power_fit_for_contrast",
           {{"a_us", std::exp(power_fit.a)}, {"exponent", power_fit.b}, {"r2_of_logs", power_fit.r2}}}};
}

}  // namespace

json LogGrowthJson(const std::vector<Slam2DStepRecord>& trace, int first_loop_step,
                   const TreemapCostModel& model) {
  json all = CostFits(trace, std::numeric_limits<int>::max());
  std::vector<double> running(trace.size());
  double max = 0;
  for (size_t k = 0; k < trace.size(); ++k) running[k] = max = std::max(max, trace[k].worst_case_cost);
  const size_t late = std::min<size_t>(3300, trace.size() - 1);
  // Median and max of the cost over half-decades of steps: a logarithmic cost rises by a constant step
  // from bin to bin, a linear one by a factor of about 3. The cost is at most (height + 1) x c(k) (k: the
  // largest node), so the bins also hold the two factors: the worst path in units of c(k), and the height.
  json bins = json::array();
  for (double lo = 10; lo < static_cast<double>(trace.size()); lo *= std::sqrt(10.0)) {
    const double hi = lo * std::sqrt(10.0);
    std::vector<double> in_bin, k_in_bin, path_in_bin, height_in_bin;
    for (const Slam2DStepRecord& r : trace) {
      if (r.step < lo || r.step >= hi) continue;
      in_bin.push_back(1e6 * r.worst_case_cost);
      k_in_bin.push_back(r.largest_node);
      path_in_bin.push_back(r.worst_case_cost / model(r.largest_node));
      height_in_bin.push_back(r.height);
    }
    if (in_bin.empty()) continue;
    const double max_in_bin = *std::max_element(in_bin.begin(), in_bin.end());
    bins.push_back({{"from_step", std::ceil(lo)},
                    {"to_step", std::ceil(std::min(hi, static_cast<double>(trace.size())))},
                    {"median_us", Median(in_bin)},
                    {"max_us", max_in_bin},
                    {"k_median", Median(k_in_bin)},
                    {"path_in_units_of_c_k_median", Median(path_in_bin)},
                    {"height_median", Median(height_in_bin)}});
  }
  json before = nullptr;
  if (first_loop_step > 0 && static_cast<size_t>(first_loop_step) < trace.size()) {
    const Slam2DStepRecord& at = At(trace, static_cast<size_t>(first_loop_step - 1));
    int k_max = 0;
    for (size_t k = 0; k < static_cast<size_t>(first_loop_step); ++k)
      k_max = std::max(k_max, trace[k].largest_node);
    before = CostFits(trace, first_loop_step);
    if (before.is_null()) before = json::object();
    before["first_loop_step"] = first_loop_step;
    before["worst_us_before_first_loop"] = 1e6 * at.worst_case_cost;
    before["k_before_first_loop"] = at.largest_node;
    before["k_max_before_first_loop"] = k_max;
    before["k_final"] = trace.back().largest_node;
    before["worst_us_final"] = 1e6 * trace.back().worst_case_cost;
    before["note"] =
        "fits over steps 10 .. first_loop_step - 1, before any landmark is seen again after loop_gap "
        "steps: the map has no large loop yet. Closing one needs separators that cut it twice, so k "
        "rises after it and the cost with about k^3 (docs/treemap.md §1.6: O(k^3 log n))";
  }
  json out = {{"by_half_decade_of_steps", bins},
              {"model", "worst_case_cost_us ~ a + b ln(step), steps >= 10"},
              {"late_step", late},
              {"worst_us_at_330", 1e6 * At(trace, 330).worst_case_cost},
              {"worst_us_at_late_step", 1e6 * At(trace, late).worst_case_cost},
              {"ratio_late_over_330", At(trace, late).worst_case_cost / At(trace, 330).worst_case_cost},
              {"running_max_ratio_late_over_330", running[late] / running[std::min<size_t>(330, late)]},
              {"log_ratio_for_reference", std::log(static_cast<double>(late)) / std::log(330.0)},
              {"before_first_loop", before},
              {"note",
               "steps grow 10x from 330 to 3300: a linear cost would grow about 10x, a logarithmic one by "
               "about ln 3300 / ln 330 = 1.4 (less with a constant term)"}};
  if (!all.is_null()) {
    out["log_fit"] = all["log_fit"];
    out["linear_fit_for_contrast"] = all["linear_fit_for_contrast"];
  }
  return out;
}

json LapGrowthJson(const std::vector<Slam2DStepRecord>& trace, int laps) {
  if (laps < 2 || trace.size() < static_cast<size_t>(2 * laps)) return nullptr;
  const size_t per_lap = (trace.size() - 1) / laps;  // trace[0] is the first pose's step
  json per = json::array();
  std::vector<double> medians, log_step, step, cost;
  for (int lap = 0; lap < laps; ++lap) {
    const size_t from = 1 + lap * per_lap, to = lap + 1 == laps ? trace.size() : from + per_lap;
    std::vector<double> in_lap;
    int height = 0, node = 0;
    for (size_t k = from; k < to; ++k) {
      const Slam2DStepRecord& r = trace[k];
      in_lap.push_back(1e6 * r.worst_case_cost);
      height = std::max(height, r.height);
      node = std::max(node, r.largest_node);
      if (lap == 0) continue;
      log_step.push_back(std::log(static_cast<double>(r.step)));
      step.push_back(r.step);
      cost.push_back(1e6 * r.worst_case_cost);
    }
    medians.push_back(Median(in_lap));
    per.push_back({{"lap", lap + 1},
                   {"from_step", trace[from].step},
                   {"to_step", trace[to - 1].step},
                   {"worst_median_us", medians.back()},
                   {"worst_max_us", *std::max_element(in_lap.begin(), in_lap.end())},
                   {"height_max", height},
                   {"largest_node_max", node},
                   {"leaves_at_end", trace[to - 1].leaves}});
  }
  const LineFit log_fit = FitLine(log_step, cost), linear_fit = FitLine(step, cost);
  const double first = static_cast<double>(trace[1 + per_lap].step), last = trace.back().step;
  return {{"laps", per},
          {"after_first_lap",
           {{"model", "worst_case_cost_us ~ a + b ln(step), laps 2 on (the map complete)"},
            {"log_fit", {{"a_us", log_fit.a}, {"b_us", log_fit.b}, {"r2", log_fit.r2}}},
            {"linear_fit_for_contrast",
             {{"a_us", linear_fit.a}, {"b_us_per_step", linear_fit.b}, {"r2", linear_fit.r2}}},
            {"median_ratio_last_lap_over_second", medians.back() / medians[1]},
            {"steps_ratio", last / first},
            {"log_ratio_for_reference", std::log(last) / std::log(first)}}}};
}

json MemoryGrowthJson(const std::vector<Slam2DStepRecord>& trace, const std::vector<StepExtra>& extra) {
  std::vector<double> n, steps, bytes;
  for (size_t k = 0; k < trace.size(); ++k) {
    n.push_back(extra[k].landmarks_seen);
    steps.push_back(trace[k].step);
    bytes.push_back(static_cast<double>(trace[k].memory_bytes));
  }
  const LineFit by_n = FitLine(n, bytes), by_step = FitLine(steps, bytes);
  const double final_bytes = bytes.empty() ? 0.0 : bytes.back();
  return {{"final_bytes", final_bytes},
          {"max_bytes", bytes.empty() ? 0.0 : *std::max_element(bytes.begin(), bytes.end())},
          {"bytes_per_landmark_final", n.empty() ? 0.0 : final_bytes / n.back()},
          {"fit_by_landmarks", {{"a_bytes", by_n.a}, {"b_bytes_per_landmark", by_n.b}, {"r2", by_n.r2}}},
          {"fit_by_steps", {{"a_bytes", by_step.a}, {"b_bytes_per_step", by_step.b}, {"r2", by_step.r2}}}};
}

Problem2D AtEstimates(Problem2D problem, const std::vector<SE2>& poses, const std::vector<Vector2>& landmarks) {
  for (size_t i = 0; i < poses.size(); ++i)
    problem.poses[i].estimate = SE2(poses[i].translation(), NormalizeAngle(poses[i].theta()));
  for (size_t j = 0; j < landmarks.size(); ++j) problem.points[j].estimate = landmarks[j];
  return problem;
}

double Chi2At(Problem2D problem, const std::vector<SE2>& poses, const std::vector<Vector2>& landmarks) {
  return Chi2(AtEstimates(std::move(problem), poses, landmarks));
}

// The treemap's estimate against Ceres on exactly the driver's current leaves (docs/treemap.md §5).
json LinearCheck(Slam2DDriver& driver, size_t poses, size_t points) {
  const Eigen::VectorXd x = driver.treemap().Estimate();
  const double treemap_cost = driver.treemap().MinimumCost();
  const auto t0 = std::chrono::steady_clock::now();
  const LinearSolveResult ceres = SolveLeavesWithCeres(driver.Leaves());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  double landmark = 0, position = 0, theta = 0;
  for (size_t j = 0; j < points; ++j) {
    const int v = driver.LandmarkVariable(static_cast<int>(j));
    if (v < 0 || std::isnan(x[v])) continue;
    for (int k = 0; k < 2; ++k) landmark = std::max(landmark, std::abs(x[v + k] - ceres.estimate[v + k]));
  }
  int kept = 0;
  for (size_t i = 0; i < poses; ++i) {
    const int v = driver.PoseVariable(static_cast<int>(i));
    if (driver.PoseDropped(static_cast<int>(i))) continue;
    ++kept;
    for (int k = 0; k < 2; ++k) position = std::max(position, std::abs(x[v + k] - ceres.estimate[v + k]));
    theta = std::max(theta, std::abs(x[v + 2] - ceres.estimate[v + 2]));
  }
  return {{"max_abs_landmark_m", landmark},
          {"max_abs_kept_pose_m", position},
          {"max_abs_kept_pose_theta_rad", theta},
          {"kept_poses", kept},
          {"within_1e-6_m", std::max(landmark, position) <= 1e-6},
          {"treemap_minimum_cost", treemap_cost},
          {"ceres_minimum_cost", ceres.minimum_cost},
          {"ceres_iterations", ceres.iterations},
          {"ceres_converged", ceres.converged},
          {"ceres_seconds", seconds},
          {"leaves", driver.treemap().leaf_count()}};
}

json Against(const std::vector<SE2>& poses, const std::vector<Vector2>& landmarks,
             const std::vector<SE2>& ref_poses, const std::vector<Vector2>& ref_landmarks,
             const std::vector<char>& use_poses) {
  return {{"landmarks", ToJson(PointDifference(landmarks, ref_landmarks))},
          {"landmarks_after_rigid_alignment", ToJson(AlignedPointDifference(landmarks, ref_landmarks))},
          {"pose_positions", ToJson(PositionDifference(poses, ref_poses, use_poses))}};
}

}  // namespace loopbench::treemap_building
