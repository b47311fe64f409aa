#include "million_loop.h"

#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "check.h"
#include "loopbench/experiments/run_support.h"
#include "loopbench/plots/frames.h"
#include "loopbench/report/json_fields.h"
#include "loopbench/report/provenance.h"
#include "loopbench/treemap/slam2d_driver.h"
#include "loopbench/treemap/solve.h"
#include "slow_steps.h"
#include "snapshot.h"

namespace loopbench::million_loop {
namespace {

using nlohmann::json;

// Seconds as milliseconds, rounded to the microsecond (the block rows' precision; `per_ms` = 1e6: to the
// nanosecond, for the modelled costs).
double Ms(double seconds, double per_ms = 1e3) { return std::round(seconds * 1e3 * per_ms) / per_ms; }

Slam2DOptions DriverOptions(const Options& o) {
  Slam2DOptions d;
  d.window = o.window;
  d.marginalize_poses = true;
  d.sparsify = o.sparsify;
  d.sparsification_distance = o.sparsification_distance;
  d.first_pose_covariance = o.first_pose_variance * Matrix3::Identity();
  d.backend.budget_factor = o.budget_factor;
  d.backend.storage = o.storage;
  d.rotate_joined_threshold = o.rotate_joined;
  d.rotate_max_leaves = o.rotate_max_leaves;
  d.rotate_checks_per_step = o.rotate_checks;
  d.step_estimate = Slam2DOptions::StepEstimate::kLevel;
  d.keep_measurements = false;
  d.record_tree_stats = false;  // O(n) per step; walked every memory_walk_every steps instead
  d.keep_trace = false;         // 3.7 M records; aggregated per block here
  return d;
}

// One row per `block` steps (the original's .dat): maxima over the block.
struct Block {
  int steps = 0;
  double max_cpu = 0, max_wall = 0, max_bookkeeping = 0, max_update = 0, max_estimate = 0;
  double sum_cpu = 0, sum_bookkeeping = 0, sum_update = 0, sum_estimate = 0;  // parts: driver's wall clock
  int max_step = -1;
  Slam2DStepRecord slowest;  // the parts of the block's slowest step (max_step)
};

// Re-observations of landmarks not seen for loop_gap steps, grouped into events: a new event when 1000
// steps passed without one, or on another level. The final loop is the last event on the start level.
struct LoopEvent {
  int first_step = 0, last_step = 0, level = 0, max_gap = 0;
  double first_step_cpu = 0, max_cpu = 0;  // max over [first_step, last_step + 500]
  int max_cpu_step = 0;
};

}  // namespace

bool Options::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (!world.IsValid(error)) return false;
  if (window < 0) return fail("window must be >= 0");
  if (!(sparsification_distance >= 0)) return fail("sparsification distance must be >= 0");
  if (!(first_pose_variance > 0)) return fail("first-pose variance must be > 0");
  if (!(budget_factor >= 0)) return fail("budget factor must be >= 0");
  if (!(rotate_joined >= 0) || rotate_max_leaves < 0 || rotate_checks < 0)
    return fail("rotation options must be >= 0");
  if (checkpoint_seconds < 0) return fail("checkpoint seconds must be >= 0");
  if (block < 1) return fail("block must be >= 1");
  if (full_estimate_every < 0) return fail("full-estimate-every must be >= 0");
  if (memory_walk_every < 1) return fail("memory-walk-every must be >= 1");
  if (loop_gap < 1) return fail("loop gap must be >= 1");
  if (!(slow_step_ms > 0)) return fail("slow-step threshold must be > 0");
  if (!(linear_tolerance > 0) || !(optimum_fraction > 0)) return fail("tolerances must be > 0");
  if (out_dir.empty()) return fail("an output directory is needed");
  if (frames.every < 1) return fail("--every must be >= 1");
  if (frames.from < 0 || (frames.to >= 0 && frames.to < frames.from))
    return fail("bad --frames-from/--frames-to");
  if (frames.width < 2 || frames.height < 2 || frames.width % 2 || frames.height % 2)
    return fail("frame size must be even and >= 2");
  return true;
}

LOOPBENCH_JSON_FIELDS(Options, window, sparsify, sparsification_distance, first_pose_variance, budget_factor,
                      rotate_joined, rotate_max_leaves, rotate_checks, checkpoint_seconds, block,
                      full_estimate_every, memory_walk_every, loop_gap, slow_step_ms, ceres_check,
                      linear_tolerance, optimum_fraction, out_dir)

json ToJson(const Options& o) {
  json j = o;
  j["world"] = o.world.ToJson();
  j["storage"] = o.storage == TreemapOptions::Storage::kFloat ? "float" : "double";
  j["frames"] = {{"dir", o.frames.dir},
                 {"every", o.frames.every},
                 {"from", o.frames.from},
                 {"to", o.frames.to},
                 {"size", {o.frames.width, o.frames.height}}};
  return j;
}

Result Run(const Options& o) {
  if (std::string why; !o.IsValid(&why)) throw std::invalid_argument("million_loop: " + why);
  std::filesystem::create_directories(o.out_dir);
  RunInputs inputs;
  inputs.seed = o.world.seed;
  inputs.command_line = o.command_line;
  json out = {{"provenance", CollectProvenance(inputs)}, {"options", ToJson(o)}};

  MillionWorld world(o.world);
  Slam2DDriver driver(DriverOptions(o));
  // The tour's length is known in advance, and the landmarks are about one story's per story (the ground
  // floor's corridor adds a little): reserved, no step pays for growing the per-variable arrays.
  const double stories = static_cast<double>(o.world.towers) * o.world.stories;
  driver.Reserve(world.total_poses(), static_cast<int>(1.1 * stories * world.landmarks_per_story()) + 10000);
  std::optional<WorldRecorder> recorder;
  if (o.ceres_check) recorder.emplace();
  StartStory start(world);  // the start story's map, for the before/after snapshots
  MapMoment before;         // with the check: the whole map at the before snapshot
  LevelFrames frames(o.frames, world, ProvenanceText(out["provenance"]));

  const bool tty = isatty(STDERR_FILENO) != 0;
  // One row per block, stored as columns (one array per quantity; a 4 x 100 run has about 18,000 rows).
  json rows = json::object(), full_estimates = json::array(), walks = json::array(),
       events_json = json::array();
  size_t row_count = 0;
  std::vector<int> last_seen;  // landmark -> last step it was observed
  std::vector<LoopEvent> events;
  Block block;
  double total_cpu = 0, total_wall = 0, slowest_cpu = 0;
  int slowest_step = -1, slowest_level = 0, waypoints = 0;
  MillionStep ms;
  experiments::StallMonitor monitor;
  SlowSteps slow(1e-3 * o.slow_step_ms);
  const double t_start = experiments::WallSeconds();
  double last_checkpoint = t_start;
  auto checkpoint = [&](int at) {
    json partial = out;
    partial["partial"] = true;
    partial["world"] = world.stats().ToJson();
    partial["totals"] = {{"steps", at + 1},
                         {"cpu_seconds", total_cpu},
                         {"run_wall_seconds", experiments::WallSeconds() - t_start},
                         {"slowest_step_cpu_ms", 1e3 * slowest_cpu},
                         {"slowest_step", slowest_step},
                         {"peak_rss_mb", experiments::PeakRssMegabytes()}};
    partial["blocks"] = rows;
    partial["full_estimates"] = full_estimates;
    partial["memory_walks"] = walks;
    const std::string path = o.out_dir + "/million_loop.partial.json";
    std::ofstream(path + ".tmp") << partial.dump() << "\n";
    std::filesystem::rename(path + ".tmp", path);
  };

  auto walk = [&](int at) {
    const TreemapStats s = driver.treemap().stats();
    walks.push_back({{"step", at},
                     {"landmarks", world.stats().landmarks},
                     {"engine_memory_mb", static_cast<double>(s.memory_bytes) / 1e6},
                     {"leaf_mb", static_cast<double>(s.leaf_bytes) / 1e6},
                     {"conditional_mb", static_cast<double>(s.conditional_bytes) / 1e6},
                     {"marginal_mb", static_cast<double>(s.marginal_bytes) / 1e6},
                     {"bookkeeping_mb", static_cast<double>(s.bookkeeping_bytes) / 1e6},
                     {"peak_rss_mb", experiments::PeakRssMegabytes()},
                     {"height", s.height},
                     {"largest_node", s.largest_node},
                     {"leaves", s.leaves},
                     {"nodes", s.nodes}});
  };

  while (world.Next(&ms)) {
    const int t = ms.pose;
    int gap = 0;
    for (const Observation& obs : ms.observations) {
      if (obs.point >= static_cast<int>(last_seen.size())) last_seen.resize(obs.point + 1, -1);
      int& seen = last_seen[static_cast<size_t>(obs.point)];
      if (seen >= 0) gap = std::max(gap, t - seen);
      seen = t;
    }
    if (recorder) recorder->Add(ms);
    start.Observe(ms);

    const bool closes = gap > o.loop_gap;
    if (closes && (events.empty() || t - events.back().last_step > 1000 || ms.level != events.back().level)) {
      events.push_back({t, t, ms.level, gap, 0, 0, t});
      if (ms.level == start.level()) {
        start.TakeBefore(driver, t);
        if (recorder) before = TakeMapMoment(driver, t, world.stats().landmarks);
      }
    } else if (closes) {
      events.back().last_step = t;
      events.back().max_gap = std::max(events.back().max_gap, gap);
    }

    const experiments::ThreadUsage u0 = experiments::ThreadUsage::Now();
    const double c0 = experiments::ThreadCpuSeconds(), w0 = experiments::WallSeconds();
    const Slam2DStepRecord& r = driver.Step(ms);
    const double cpu = experiments::ThreadCpuSeconds() - c0, wall = experiments::WallSeconds() - w0;
    slow.Add(t, w0, wall, cpu, experiments::ThreadUsage::Now() - u0, r);
    total_cpu += cpu;
    total_wall += wall;
    if (cpu > slowest_cpu) slowest_cpu = cpu, slowest_step = t, slowest_level = ms.level;
    if (!events.empty() && t == events.back().first_step) events.back().first_step_cpu = cpu;
    if (!events.empty() && t <= events.back().last_step + 500 && cpu > events.back().max_cpu) {
      events.back().max_cpu = cpu;
      events.back().max_cpu_step = t;
    }
    frames.Observe(ms, driver);
    ++block.steps;
    block.sum_cpu += cpu;
    if (cpu > block.max_cpu) block.max_cpu = cpu, block.max_step = t, block.slowest = r;
    block.max_wall = std::max(block.max_wall, wall);
    block.max_bookkeeping = std::max(block.max_bookkeeping, r.bookkeeping_seconds + r.relinearize_seconds);
    block.max_update = std::max(block.max_update, r.update_seconds);
    block.max_estimate = std::max(block.max_estimate, r.estimate_seconds);
    block.sum_bookkeeping += r.bookkeeping_seconds + r.relinearize_seconds;
    block.sum_update += r.update_seconds;
    block.sum_estimate += r.estimate_seconds;

    if (ms.waypoint) {
      ++waypoints;
      if (o.full_estimate_every > 0 && waypoints % o.full_estimate_every == 0) {
        const double f0 = experiments::ThreadCpuSeconds(), fw = experiments::WallSeconds();
        const int estimated = driver.EstimateAll();
        full_estimates.push_back({{"step", t},
                                  {"landmarks", world.stats().landmarks},
                                  {"estimated_variables", estimated},
                                  {"cpu_ms", 1e3 * (experiments::ThreadCpuSeconds() - f0)},
                                  {"wall_start", fw},
                                  {"wall_ms", 1e3 * (experiments::WallSeconds() - fw)}});
      }
    }
    if ((t + 1) % o.memory_walk_every == 0) walk(t);
    if (block.steps == o.block) {
      const MillionStats& ws = world.stats();
      const std::pair<const char*, json> row[] = {
          {"step", t},
          {"n", ws.landmarks},
          {"m", ws.observations},
          {"p", ws.poses},
          {"leaves", driver.treemap().leaf_count()},
          {"max_step_cpu_ms", Ms(block.max_cpu)},
          {"max_step_at", block.max_step},
          {"mean_step_cpu_ms", Ms(block.sum_cpu / block.steps)},
          {"max_step_wall_ms", Ms(block.max_wall)},
          {"max_bookkeeping_ms", Ms(block.max_bookkeeping)},
          {"max_update_ms", Ms(block.max_update)},
          {"max_estimate_ms", Ms(block.max_estimate)},
          {"mean_bookkeeping_ms", Ms(block.sum_bookkeeping / block.steps)},
          {"mean_update_ms", Ms(block.sum_update / block.steps)},
          {"mean_estimate_ms", Ms(block.sum_estimate / block.steps)},
          {"slowest_insert_ms", Ms(block.slowest.work.insert_seconds)},
          {"slowest_kl_ms", Ms(block.slowest.work.kl_seconds)},
          {"slowest_join_ms", Ms(block.slowest.work.join_seconds)},
          {"slowest_sparsify_ms", Ms(block.slowest.work.sparsify_seconds)},
          {"slowest_update_ms", Ms(block.slowest.update_seconds)},
          {"slowest_estimate_ms", Ms(block.slowest.estimate_seconds)},
          {"slowest_modelled_ms", Ms(block.slowest.work.modelled_seconds)},
          {"slowest_budget_ms", Ms(block.slowest.work.budget_seconds)},
          {"slowest_list_updates", block.slowest.work.list_updates},
          {"slowest_kl_runs", block.slowest.work.kl_runs},
          {"worst_case_cost_ms", Ms(driver.treemap().WorstCaseCost(), 1e6)},
          {"peak_rss_mb", experiments::PeakRssMegabytes()}};
      for (const auto& [key, value] : row) rows[key].push_back(value);
      ++row_count;
      block = Block{};
      if (o.checkpoint_seconds > 0 && experiments::WallSeconds() - last_checkpoint > o.checkpoint_seconds) {
        checkpoint(t);
        last_checkpoint = experiments::WallSeconds();
      }
      if (tty && row_count % 50 == 0) {
        std::cerr << "\rmillion_loop: step " << t << ", n " << ws.landmarks << ", "
                  << static_cast<int>(experiments::WallSeconds() - t_start) << " s    " << std::flush;
      }
    }
  }
  if (tty) std::cerr << "\n";
  const int last = world.stats().poses - 1;

  // The end: a full estimate (timed), the after-snapshot, a last walk over the tree.
  const double f0 = experiments::ThreadCpuSeconds();
  driver.EstimateAll();
  const double final_full_ms = 1e3 * (experiments::ThreadCpuSeconds() - f0);
  start.TakeAfter(driver, last);
  walk(last);
  const Slam2DStats ds = driver.stats();

  for (const LoopEvent& e : events) {
    events_json.push_back({{"first_step", e.first_step},
                           {"last_step", e.last_step},
                           {"level", e.level},
                           {"max_gap_steps", e.max_gap},
                           {"first_step_cpu_ms", 1e3 * e.first_step_cpu},
                           {"max_step_cpu_ms", 1e3 * e.max_cpu},
                           {"max_step_at", e.max_cpu_step}});
  }
  double max_full = final_full_ms;
  for (const json& f : full_estimates) max_full = std::max(max_full, f["cpu_ms"].get<double>());
  double peak_engine_mb = 0;
  for (const json& w : walks) peak_engine_mb = std::max(peak_engine_mb, w["engine_memory_mb"].get<double>());

  out["world"] = world.stats().ToJson();
  out["world"]["original"] = FreseMillionReferenceStats();
  out["totals"] = {{"steps", last + 1},
                   {"cpu_seconds", total_cpu},
                   {"wall_seconds", total_wall},
                   {"run_wall_seconds", experiments::WallSeconds() - t_start},
                   {"mean_step_cpu_ms", 1e3 * total_cpu / std::max(1, last + 1)},
                   {"slowest_step_cpu_ms", 1e3 * slowest_cpu},
                   {"slowest_step", slowest_step},
                   {"slowest_step_level", slowest_level},
                   {"final_full_estimate_cpu_ms", final_full_ms},
                   {"max_full_estimate_cpu_ms", max_full},
                   {"peak_engine_memory_mb", peak_engine_mb},
                   {"peak_rss_mb", experiments::PeakRssMegabytes()},
                   {"poses_dropped", ds.dropped_poses},
                   {"poses_sparsified", ds.sparsified_poses},
                   {"frames_written", frames.written()},
                   {"rotated_leaves", ds.rotated_leaves},
                   {"backend", ToJson(ds.backend)}};
  const LoopEvent* final_loop = nullptr;
  for (const LoopEvent& e : events) {
    if (e.level == start.level()) final_loop = &e;
  }
  if (final_loop == nullptr && !events.empty()) final_loop = &events.back();
  out["final_loop"] =
      final_loop ? events_json[static_cast<size_t>(final_loop - events.data())] : json(nullptr);
  out["loop_events"] = events_json;
  out["slow_steps"] = slow.ToJson(monitor);
  for (json& f : full_estimates) {  // the stalls seen while each full estimate ran
    const double from = f["wall_start"].get<double>();
    f["stall_ms"] = 1e3 * monitor.Overlap(from, from + 1e-3 * f["wall_ms"].get<double>());
    f.erase("wall_start");
  }
  out["blocks"] = rows;
  out["full_estimates"] = full_estimates;
  out["memory_walks"] = walks;

  Result result;
  if (recorder) {
    CheckResult check =
        CheckAgainstCeres(driver, *recorder, world, o, before, start.before_ids(), start.after_ids());
    out["ceres_check"] = check.json;
    result.check_passed = check.passed;
    start.SetChecks(std::move(check.before), std::move(check.after));
  } else {
    out["quality"] = {
        {"skipped",
         "no batch solve: the optimum of a world this large is not computed (--ceres-check on small worlds; "
         "the map quality of the largest million worlds a batch solve takes is the complexity sweep's, "
         "results/complexity)"}};
  }
  start.Write(o.out_dir, &out);
  std::ofstream(o.out_dir + "/million_loop.json") << out.dump() << "\n";
  std::filesystem::remove(o.out_dir + "/million_loop.partial.json");

  std::ostringstream s;
  s << "# Treemap on the million-landmark loop (" << o.world.towers << " towers x " << o.world.stories
    << " stories)\n\n"
    << "n / m / p: " << world.stats().landmarks << " / " << world.stats().observations << " / "
    << world.stats().poses << " (original 1,032,271 / 14,463,587 / 3,708,301)\n"
    << "slowest step: " << 1e3 * slowest_cpu << " ms CPU at step " << slowest_step << " (original 21.0 ms)\n"
    << "mean step: " << 1e3 * total_cpu / std::max(1, last + 1) << " ms CPU\n"
    << "full estimate: " << final_full_ms << " ms at the end, max " << max_full
    << " ms (original 421-442 ms)\n"
    << "engine memory: " << peak_engine_mb << " MB, peak RSS " << experiments::PeakRssMegabytes()
    << " MB (original 1,050.6 MB)\n";
  const json& end = walks.back();
  s << "engine memory at the end (" << (o.storage == TreemapOptions::Storage::kFloat ? "float" : "double")
    << " factors): " << end["engine_memory_mb"].get<double>() << " MB = leaf rows "
    << end["leaf_mb"].get<double>() << " + conditionals " << end["conditional_mb"].get<double>()
    << " + marginals " << end["marginal_mb"].get<double>() << " + bookkeeping "
    << end["bookkeeping_mb"].get<double>() << " MB\n";
  if (final_loop) {
    s << "final loop: closes at step " << final_loop->first_step << " (level " << final_loop->level
      << "), that step " << 1e3 * final_loop->first_step_cpu << " ms, slowest around it "
      << 1e3 * final_loop->max_cpu << " ms at step " << final_loop->max_cpu_step << "\n";
  }
  if (out.contains("ceres_check")) s << CheckSummary(out["ceres_check"]);
  result.summary = s.str();
  std::ofstream(o.out_dir + "/summary.md") << result.summary;
  return result;
}

}  // namespace loopbench::million_loop
