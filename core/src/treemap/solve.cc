#include "loopbench/treemap/solve.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "loopbench/geometry/angles.h"
#include "loopbench/model/chi2.h"
#include "loopbench/model/input_error.h"

namespace loopbench {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point from, Clock::time_point to) {
  return std::chrono::duration<double>(to - from).count();
}

// The driver's estimates into the problem (theta wrapped), moved rigidly so that the gauge pose keeps the
// estimate it had in the input when it is not the first pose (the prior held the first one).
void WriteBack(const Slam2DDriver& driver, int gauge, const SE2& gauge_input, Problem2D* problem) {
  SE2 move;
  if (gauge >= 0) move = gauge_input * Inverse(driver.PoseEstimate(gauge));
  for (size_t i = 0; i < problem->poses.size(); ++i) {
    const SE2 x = move * driver.PoseEstimate(static_cast<int>(i));
    problem->poses[i].estimate = SE2(x.translation(), NormalizeAngle(x.theta()));
  }
  for (size_t j = 0; j < problem->points.size(); ++j) {
    if (driver.HasLandmark(static_cast<int>(j))) {
      problem->points[j].estimate = TransformPoint(move, driver.LandmarkEstimate(static_cast<int>(j)));
    }
  }
}

// The record whose information has the largest eigenvalue (edges, then observations; the first of equals):
// its line, that eigenvalue and its ratio to the record's smallest.
struct StrongestRecord {
  int line = 0;
  double strongest = 0.0, ratio = 0.0;
};

StrongestRecord FindStrongestRecord(const Problem2D& problem) {
  StrongestRecord r;
  auto consider = [&r](const auto& information, int line) {
    const auto eigenvalues = information.template selfadjointView<Eigen::Upper>().eigenvalues();
    if (eigenvalues.maxCoeff() > r.strongest)
      r = {line, eigenvalues.maxCoeff(), eigenvalues.maxCoeff() / eigenvalues.minCoeff()};
  };
  for (const PoseEdge& e : problem.edges) consider(e.information, e.line);
  for (const Observation& o : problem.observations) consider(o.information, o.line);
  return r;
}

// A rank-deficient elimination (Treemap::Estimate throws std::range_error): the readers admit only positive
// definite information, so rounding of information ratios beyond double precision caused it.
[[noreturn]] void RejectRankDeficient(const Problem2D& problem, const std::range_error& e) {
  const StrongestRecord r = FindStrongestRecord(problem);
  char numbers[96];
  std::snprintf(numbers, sizeof(numbers), " (information %.3g, %.3g times its weakest axis)", r.strongest,
                r.ratio);
  throw InputError(problem.source, r.line,
                   std::string(e.what()) +
                       ": information ratios beyond what treemap resolves in double precision; the "
                       "strongest is this record's" +
                       numbers);
}

}  // namespace

bool TreemapSolveOptions::IsValid(std::string* error) const {
  if (!driver.IsValid(error)) return false;
  if (final_relinearizations < 0) {
    if (error) *error = "final_relinearizations must be >= 0";
    return false;
  }
  if (final_relinearizations > 0 && !driver.keep_measurements && driver.window == 0) {
    if (error) *error = "final_relinearizations need keep_measurements or a window";
    return false;
  }
  if (!(convergence_tolerance >= 0.0)) {
    if (error) *error = "convergence_tolerance must be >= 0";
    return false;
  }
  return true;
}

std::string TreemapSummary::BriefReport() const {
  char line[320];
  std::snprintf(
      line, sizeof(line),
      "treemap: %d steps, %.3f s (slowest step %d: %.2f ms, median %.3f ms); chi2 incremental %.10g, "
      "final %.10g after %zu relinearisations%s",
      steps, seconds, slowest_step, 1e3 * slowest_step_seconds, 1e3 * median_step_seconds, incremental_chi2,
      final_chi2, relinearization_chi2.size(), converged ? " (converged)" : "");
  return line;
}

TreemapSummary SolveTreemap(const TreemapSolveOptions& options, Problem2D* problem) {
  if (std::string why; !options.IsValid(&why)) throw std::invalid_argument("SolveTreemap: " + why);
  if (problem->poses.empty()) throw std::invalid_argument("SolveTreemap: the problem has no poses");
  const std::vector<int> gauges = problem->GaugePoses();
  if (!problem->fixed_points.empty() || gauges.size() != 1) {
    throw std::invalid_argument("SolveTreemap: treemap needs a gauge of one pose (the prior on the first)");
  }
  ProblemStepSource steps(*problem);

  TreemapSummary summary;
  summary.initial_chi2 = Chi2(*problem);
  summary.pose_edges = static_cast<int>(problem->edges.size());
  summary.observations = static_cast<int>(problem->observations.size());
  Slam2DOptions driver_options = options.driver;
  switch (options.marginalize) {
    case TreemapSolveOptions::Marginalize::kAuto:
      driver_options.marginalize_poses = !problem->points.empty() && steps.odometry_only();
      break;
    case TreemapSolveOptions::Marginalize::kYes:
      driver_options.marginalize_poses = true;
      break;
    case TreemapSolveOptions::Marginalize::kNo:
      driver_options.marginalize_poses = false;
      break;
  }
  summary.marginalize_poses = driver_options.marginalize_poses;
  const int gauge = gauges.front() == steps.first_pose() ? -1 : gauges.front();
  const SE2 gauge_input = problem->poses[static_cast<size_t>(gauges.front())].estimate;

  Slam2DDriver driver(driver_options);
  try {
    for (Step step; steps.Next(&step);) {
      const Slam2DStepRecord& record = driver.Step(step);
      if (options.step_observer) options.step_observer(driver, record);
    }
  } catch (const std::range_error& e) {
    RejectRankDeficient(*problem, e);
  }
  summary.steps = steps.size();
  const Clock::time_point t0 = Clock::now();
  try {
    driver.EstimateAll();
  } catch (const std::range_error& e) {
    RejectRankDeficient(*problem, e);
  }
  summary.final_estimate_seconds = Seconds(t0, Clock::now());
  WriteBack(driver, gauge, gauge_input, problem);
  summary.incremental_chi2 = Chi2(*problem);
  summary.final_chi2 = summary.incremental_chi2;

  double previous = summary.incremental_chi2;
  for (int pass = 0; pass < options.final_relinearizations; ++pass) {
    const Clock::time_point t1 = Clock::now();
    try {
      driver.RelinearizeAll();
      driver.EstimateAll();
    } catch (const std::range_error& e) {
      RejectRankDeficient(*problem, e);
    }
    summary.relinearization_seconds += Seconds(t1, Clock::now());
    WriteBack(driver, gauge, gauge_input, problem);
    summary.final_chi2 = Chi2(*problem);
    summary.relinearization_chi2.push_back(summary.final_chi2);
    summary.converged = std::abs(summary.final_chi2 - previous) <=
                        options.convergence_tolerance * std::abs(summary.final_chi2);
    previous = summary.final_chi2;
  }

  summary.trace = driver.trace();
  std::vector<double> step_times;
  for (const Slam2DStepRecord& r : summary.trace) {
    step_times.push_back(r.total_seconds());
    summary.step_seconds += r.total_seconds();
    if (r.total_seconds() > summary.slowest_step_seconds || summary.slowest_step < 0) {
      summary.slowest_step_seconds = r.total_seconds();
      summary.slowest_step = r.step;
    }
  }
  if (!step_times.empty()) {
    std::nth_element(step_times.begin(), step_times.begin() + static_cast<long>(step_times.size() / 2),
                     step_times.end());
    summary.median_step_seconds = step_times[step_times.size() / 2];
  }
  summary.seconds = summary.step_seconds + summary.final_estimate_seconds + summary.relinearization_seconds;
  summary.driver = driver.stats();
  summary.dropped_poses = summary.driver.dropped_poses;
  summary.sparsified_poses = summary.driver.sparsified_poses;
  return summary;
}

}  // namespace loopbench
