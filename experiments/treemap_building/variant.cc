#include "variant.h"

#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>

#include "analysis.h"
#include "loopbench/experiments/map_snapshot.h"
#include "loopbench/experiments/run_support.h"
#include "loopbench/geometry/angles.h"
#include "loopbench/io/format.h"
#include "loopbench/treemap/solve.h"

namespace loopbench::treemap_building {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

Slam2DOptions DriverOptions(const VariantSpec& v, const Options& o) {
  Slam2DOptions d;
  d.window = o.window;
  d.backend.storage = o.storage;
  d.marginalize_poses = !v.keep_poses;
  d.sparsify = v.sparsify;
  d.filter_revisits = v.filter_revisits;
  d.sparsification_distance = o.sparsification_distance;
  d.settle_steps = o.settle_steps;
  d.backend.join = o.join_factor > 0;
  if (o.join_factor > 0) d.backend.join_factor = o.join_factor;
  d.first_pose_covariance = o.first_pose_variance * Matrix3::Identity();
  d.rotate_joined_threshold = o.rotate_joined;
  d.rotate_max_leaves = o.rotate_max_leaves;
  d.rotate_checks_per_step = o.rotate_checks;
  return d;
}

std::vector<SE2> Poses(const Slam2DDriver& d, size_t count) {
  std::vector<SE2> poses;
  for (size_t i = 0; i < count; ++i) poses.push_back(d.PoseEstimate(static_cast<int>(i)));
  return poses;
}

std::vector<Vector2> Landmarks(const Slam2DDriver& d, size_t count) {
  std::vector<Vector2> l;
  for (size_t j = 0; j < count; ++j)
    l.push_back(d.HasLandmark(static_cast<int>(j)) ? d.LandmarkEstimate(static_cast<int>(j))
                                                   : Vector2(kNaN, kNaN));
  return l;
}

struct Drive {
  std::unique_ptr<Slam2DDriver> driver;
  std::vector<double> cpu;  // thread CPU seconds of each Step() call
  double wall = 0;          // all Step() calls
};

// One run over every step. Instrumented: the tree's statistics after every step (the driver's trace and
// `extra`) and the pose estimates each leaf keeps as its linearisation point once it leaves the window
// (`linearised`; approximately: the estimate the last relinearisation used). Those walks cost time inside
// Step(), so the timed runs are not instrumented.
// With `frames`, a frame is drawn after each Step() call, outside its clocks.
Drive RunOnce(Slam2DOptions options, const std::vector<Step>& steps, std::vector<StepExtra>* extra,
              std::vector<SE2>* linearised, TreemapFrameWriter* frames = nullptr) {
  options.record_tree_stats = extra != nullptr;
  Drive d;
  d.driver = std::make_unique<Slam2DDriver>(options);
  std::int64_t qr = 0, lists = 0;
  for (size_t k = 0; k < steps.size(); ++k) {
    const Clock::time_point t0 = Clock::now();
    const double c0 = experiments::ThreadCpuSeconds();
    const Slam2DStepRecord& record = d.driver->Step(steps[k]);
    d.cpu.push_back(experiments::ThreadCpuSeconds() - c0);
    d.wall += Since(t0);
    if (frames != nullptr) frames->Observe(*d.driver, record);
    if (extra == nullptr) continue;
    const TreemapStats s = d.driver->treemap().stats();
    (*extra)[k] = {d.driver->stats().landmarks, s.largest_passed, s.qr_count - qr, s.list_updates - lists};
    qr = s.qr_count, lists = s.list_updates;
    const size_t lag = static_cast<size_t>(std::max(options.window - 1, 0));
    if (k >= lag) {
      const int pose = steps[k - lag].pose;
      (*linearised)[static_cast<size_t>(pose)] = d.driver->PoseEstimate(pose);
    }
  }
  return d;
}

// Frames of this variant's growing map into frames_dir/<variant>/, or null without --frames.
std::unique_ptr<TreemapFrameWriter> MakeFrameWriter(const VariantSpec& v, const Input& in, const Options& o) {
  if (o.frames_dir.empty()) return nullptr;
  FrameOptions f;
  f.dir = (std::filesystem::path(o.frames_dir) / v.name).string();
  f.every = o.frames_every;
  f.width = o.frame_width;
  f.height = o.frame_height;
  f.text = ProvenanceText(in.provenance);
  f.text["variant"] = v.name;
  f.text["Caption"] = in.name + " (treemap, " + v.name + ")";
  Problem2D truth;
  if (!in.true_poses.empty()) {
    truth = in.problem;
    for (size_t i = 0; i < truth.poses.size(); ++i) truth.poses[i].estimate = in.true_poses[i];
    for (size_t j = 0; j < truth.points.size(); ++j) truth.points[j].estimate = in.true_landmarks[j];
  }
  return std::make_unique<TreemapFrameWriter>(f, in.problem, in.true_poses.empty() ? nullptr : &truth,
                                              in.plan ? &*in.plan : nullptr);
}

json Quantiles(std::vector<double> seconds, const char* suffix) {
  const std::vector<double> by_step = seconds;
  std::sort(seconds.begin(), seconds.end());
  const auto q = [&](double f) {
    return 1e3 * seconds[static_cast<size_t>(f * static_cast<double>(seconds.size() - 1))];
  };
  double sum = 0;
  for (double t : seconds) sum += t;
  const std::string x(suffix);
  return {{"median_step_ms" + x, q(0.5)},
          {"p90_step_ms" + x, q(0.9)},
          {"p99_step_ms" + x, q(0.99)},
          {"slowest_step_ms" + x, 1e3 * seconds.back()},
          {"slowest_step" + x, std::max_element(by_step.begin(), by_step.end()) - by_step.begin()},
          {"steps_seconds" + x, sum}};
}

}  // namespace

VariantResult RunVariant(const VariantSpec& v, const Input& in, const std::vector<Step>& steps,
                         const Reference& ref, const Options& o) {
  const Slam2DOptions driver_options = DriverOptions(v, o);
  std::vector<StepExtra> extra(steps.size());
  std::vector<SE2> linearised(steps.size(), SE2(kNaN, kNaN, kNaN));
  std::unique_ptr<TreemapFrameWriter> frames = MakeFrameWriter(v, in, o);
  Drive instrumented = RunOnce(driver_options, steps, &extra, &linearised, frames.get());
  std::vector<std::vector<Slam2DStepRecord>> traces;
  std::vector<std::vector<double>> cpus;
  std::vector<double> walls;
  std::vector<std::int64_t> qr_totals = {instrumented.driver->treemap().stats().qr_count};
  std::unique_ptr<Slam2DDriver> driver;
  for (int rep = 0; rep < o.repetitions; ++rep) {
    Drive d = RunOnce(driver_options, steps, nullptr, nullptr);
    traces.push_back(d.driver->trace());
    cpus.push_back(d.cpu);
    walls.push_back(d.wall);
    qr_totals.push_back(d.driver->treemap().stats().qr_count);
    driver = std::move(d.driver);
    experiments::Progress("treemap_building", std::string(v.name) + ": run " + std::to_string(rep + 1) +
                                                  " of " + std::to_string(o.repetitions) + ", " +
                                                  std::to_string(walls.back()) + " s");
  }
  if (o.repetitions == 0) {  // quick: the instrumented run's times (its tree walks inflate the CPU times)
    traces.push_back(instrumented.driver->trace());
    cpus.push_back(instrumented.cpu);
    walls.push_back(instrumented.wall);
  }
  // Per-step medians over the timed runs; the tree's columns from the instrumented run (deterministic).
  std::vector<Slam2DStepRecord> trace = MedianTrace(traces);
  const std::vector<Slam2DStepRecord>& tree_trace = instrumented.driver->trace();
  for (size_t k = 0; k < trace.size(); ++k) {
    trace[k].height = tree_trace[k].height;
    trace[k].largest_node = tree_trace[k].largest_node;
    trace[k].memory_bytes = tree_trace[k].memory_bytes;
    trace[k].worst_case_cost = tree_trace[k].worst_case_cost;
  }
  if (driver == nullptr) {
    driver = std::move(instrumented.driver);
  } else {
    instrumented.driver.reset();
  }
  std::vector<double> cpu(steps.size()), wall(steps.size());
  for (size_t k = 0; k < steps.size(); ++k) {
    std::vector<double> c;
    for (const auto& run : cpus) c.push_back(run[k]);
    std::nth_element(c.begin(), c.begin() + static_cast<long>(c.size() / 2), c.end());
    cpu[k] = extra[k].cpu_seconds = c[c.size() / 2];
    wall[k] = trace[k].total_seconds();
  }
  const double rss_after_run = experiments::CurrentRssMegabytes();

  // Full estimate (back-substitution over the whole tree; the tree is up to date): median of 5.
  std::vector<double> full;
  for (int r = 0; r < 5; ++r) {
    const Clock::time_point t0 = Clock::now();
    driver->EstimateAll();
    full.push_back(Since(t0));
  }
  std::sort(full.begin(), full.end());
  double sums[4] = {0, 0, 0, 0};
  for (const Slam2DStepRecord& r : trace) {
    sums[0] += r.bookkeeping_seconds, sums[1] += r.relinearize_seconds, sums[2] += r.update_seconds,
        sums[3] += r.estimate_seconds;
  }
  json totals = Quantiles(cpu, "");
  totals.update(Quantiles(wall, "_wall"));
  totals.update(
      {{"steps", trace.size()},
       {"repetitions", o.repetitions},
       {"wall_seconds_per_run", walls},
       {"full_estimate_ms", 1e3 * full[2]},
       {"split_wall_seconds",
        {{"bookkeeping", sums[0]}, {"relinearize", sums[1]}, {"update", sums[2]}, {"estimate", sums[3]}}},
       {"note",
        "per step, the median over the timed runs of: thread CPU time of Slam2DDriver::Step (no suffix) "
        "and the driver's own steady-clock parts (_wall; bookkeeping + relinearize + update + "
        "estimate); CPU time is the one a loaded shared machine does not inflate"}});
  const Slam2DStats ds = driver->stats();
  int max_node = 0, max_height = 0, max_passed = 0;
  for (size_t k = 0; k < trace.size(); ++k) {
    max_node = std::max(max_node, trace[k].largest_node);
    max_height = std::max(max_height, trace[k].height);
    max_passed = std::max(max_passed, extra[k].largest_passed);
  }
  VariantResult result;
  json& r = result.record;
  r["variant"] = v.name;
  r["description"] = v.description;
  TreemapSolveOptions solve_options;
  solve_options.driver = driver_options;
  solve_options.marginalize =
      v.keep_poses ? TreemapSolveOptions::Marginalize::kNo : TreemapSolveOptions::Marginalize::kYes;
  r["driver_options"] = ToJson(solve_options);
  r["driver_options"].erase("final_relinearizations");
  r["driver_options"].erase("convergence_tolerance");
  r["totals"] = totals;
  r["tree"] = {{"final", ToJson(ds.backend)},
               {"k_largest_node_max_over_steps", max_node},
               {"k_largest_passed_max_over_steps", max_passed},
               {"height_max_over_steps", max_height},
               {"deterministic_over_runs",
                std::all_of(qr_totals.begin(), qr_totals.end(), [&](auto q) { return q == qr_totals[0]; })}};
  r["driver"] = ToJson(ds);
  r["memory"] = MemoryGrowthJson(trace, extra);
  r["memory"]["current_rss_mb_after_run"] = rss_after_run;
  r["memory"]["peak_rss_mb_so_far"] = experiments::PeakRssMegabytes();
  r["memory"]["note"] =
      "bytes: the backend's own count (matrices, lists, node records); RSS: the whole process "
      "(world, Ceres' optimum, earlier variants included)";
  r["worst_case_cost_growth"] =
      LogGrowthJson(trace, FirstLoopClosure(steps, o.loop_gap), driver->options().backend.cost);
  if (o.laps > 1) r["worst_case_cost_by_lap"] = LapGrowthJson(trace, o.laps);

  // Accuracy of the incremental map (after the last step and a full estimate).
  json accuracy;
  accuracy["linear_check"] = LinearCheck(*driver, in.problem.poses.size(), in.problem.points.size());
  driver->EstimateAll();
  result.poses = Poses(*driver, in.problem.poses.size());
  result.landmarks = Landmarks(*driver, in.problem.points.size());
  std::vector<char> kept(in.problem.poses.size());
  for (size_t i = 0; i < kept.size(); ++i) kept[i] = !driver->PoseDropped(static_cast<int>(i));
  result.keeps_poses = std::all_of(kept.begin(), kept.end(), [](char k) { return k != 0; });
  accuracy["chi2"] = Chi2At(in.problem, result.poses, result.landmarks);
  accuracy["chi2_note"] = "poses dropped by joins or sparsification count at their estimate when dropped";
  result.chi2_given_landmarks = Chi2GivenLandmarks(in.problem, result.poses, result.landmarks);
  accuracy["chi2_given_landmarks"] = result.chi2_given_landmarks;
  accuracy["chi2_given_landmarks_note"] = "min over all poses (Ceres) with the landmarks held at this map";
  if (ref.has_optimum) {
    json opt = Against(result.poses, result.landmarks, ref.optimum_poses, ref.optimum_landmarks, kept);
    opt["chi2_star"] = ref.chi2_star;
    opt["chi2_over_chi2_star"] = accuracy["chi2"].get<double>() / ref.chi2_star;
    opt["chi2_given_landmarks_over_chi2_star"] = result.chi2_given_landmarks / ref.chi2_star;
    opt["pose_positions_all"] = ToJson(PositionDifference(result.poses, ref.optimum_poses));
    accuracy["vs_ceres_optimum"] = opt;
    // Why the incremental map is not the optimum: each leaf keeps the linearisation point it had when it
    // left the window, before later loop closures corrected it.
    double sum_theta = 0, max_theta = 0;
    std::vector<SE2> lin_poses, opt_poses;
    for (size_t i = 0; i < linearised.size(); ++i) {
      if (std::isnan(linearised[i].x())) continue;
      const double d = std::abs(NormalizeAngle(linearised[i].theta() - ref.optimum_poses[i].theta()));
      sum_theta += d * d, max_theta = std::max(max_theta, d);
      lin_poses.push_back(linearised[i]), opt_poses.push_back(ref.optimum_poses[i]);
    }
    accuracy["linearization_points_vs_ceres_optimum"] = {
        {"pose_positions", ToJson(PositionDifference(lin_poses, opt_poses))},
        {"heading_rms_rad",
         std::sqrt(sum_theta / std::max<double>(1.0, static_cast<double>(lin_poses.size())))},
        {"heading_max_rad", max_theta},
        {"note",
         "pose estimates when their leaf left the relinearisation window (approximately the point it "
         "stays linearised at), against the optimum"}};
  }
  if (!in.true_poses.empty()) {
    json t = Against(result.poses, result.landmarks, in.true_poses, in.true_landmarks, {});
    t["pose_positions_kept_only"] = ToJson(PositionDifference(result.poses, in.true_poses, kept));
    accuracy["vs_ground_truth"] = t;
  }

  // Exact only: Gauss-Newton passes over every leaf (all measurements kept), towards the nonlinear optimum.
  if (v.keep_poses && o.exact_relinearizations > 0) {
    json passes = json::array();
    for (int pass = 0; pass < o.exact_relinearizations; ++pass) {
      const Clock::time_point t0 = Clock::now();
      driver->RelinearizeAll();
      driver->EstimateAll();
      const double seconds = Since(t0);
      const std::vector<SE2> p = Poses(*driver, in.problem.poses.size());
      const std::vector<Vector2> l = Landmarks(*driver, in.problem.points.size());
      json row = {{"pass", pass + 1}, {"seconds", seconds}, {"chi2", Chi2At(in.problem, p, l)}};
      if (ref.has_optimum)
        row["vs_ceres_optimum"] = Against(p, l, ref.optimum_poses, ref.optimum_landmarks, {});
      if (!in.true_poses.empty())
        row["vs_ground_truth"] = Against(p, l, in.true_poses, in.true_landmarks, {});
      passes.push_back(row);
      result.relinearized_poses = p;
      result.relinearized_landmarks = l;
    }
    accuracy["after_relinearization_passes"] = passes;
    accuracy["linear_check_after_passes"] =
        LinearCheck(*driver, in.problem.poses.size(), in.problem.points.size());
  }
  r["accuracy"] = accuracy;
  r["series"] = SeriesJson(trace, extra, o.series_every);
  if (frames != nullptr) {
    r["frames"] = {{"dir", (std::filesystem::path(o.frames_dir) / v.name).string()},
                   {"every", o.frames_every},
                   {"written", frames->frames()},
                   {"note", "drawn during the instrumented run, after each Step() and outside its clocks"}};
  }
  if (o.write_maps) {
    Problem2D map = in.problem;
    for (size_t i = 0; i < map.poses.size(); ++i)
      map.poses[i].estimate = SE2(result.poses[i].translation(), NormalizeAngle(result.poses[i].theta()));
    for (size_t j = 0; j < map.points.size(); ++j) map.points[j].estimate = result.landmarks[j];
    WriteProblemFile(map, (std::filesystem::path(o.out_dir) / (std::string(v.name) + ".g2o")).string(),
                     FileFormat::kG2o);
  }
  return result;
}

}  // namespace loopbench::treemap_building
