#include "loopbench/treemap/solve.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "loopbench/geometry/angles.h"
#include "loopbench/model/chi2.h"
#include "loopbench/model/input_error.h"

namespace loopbench {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point from, Clock::time_point to) {
  return std::chrono::duration<double>(to - from).count();
}

// The problem cut into robot steps: steps[k] belongs to the pose of rank k in id order.
struct StepPlan {
  std::vector<int> order;  // rank -> pose index
  std::vector<std::vector<int>> edges;
  std::vector<std::vector<int>> observations;
  bool odometry_only = true;  // every pose edge joins poses adjacent in id order
};

StepPlan PlanSteps(const Problem2D& problem) {
  StepPlan plan;
  plan.order = problem.PosesById();
  const size_t n = plan.order.size();
  std::vector<int> rank(n);
  for (size_t k = 0; k < n; ++k) rank[static_cast<size_t>(plan.order[k])] = static_cast<int>(k);
  plan.edges.resize(n);
  plan.observations.resize(n);
  for (size_t e = 0; e < problem.edges.size(); ++e) {
    const int a = rank[static_cast<size_t>(problem.edges[e].from)];
    const int b = rank[static_cast<size_t>(problem.edges[e].to)];
    plan.edges[static_cast<size_t>(std::max(a, b))].push_back(static_cast<int>(e));
    if (std::abs(a - b) != 1) plan.odometry_only = false;
  }
  for (size_t o = 0; o < problem.observations.size(); ++o) {
    plan.observations[static_cast<size_t>(rank[static_cast<size_t>(problem.observations[o].pose)])].push_back(
        static_cast<int>(o));
  }
  for (size_t k = 1; k < n; ++k) {
    if (plan.edges[k].empty()) {
      const PoseVertex& pose = problem.poses[static_cast<size_t>(plan.order[k])];
      throw InputError(problem.source, pose.line,
                       "pose " + std::to_string(pose.id) +
                           " has no edge to a pose with a lower id (treemap adds the poses in id order, each "
                           "linked to an earlier one)");
    }
  }
  return plan;
}

Slam2DStep MakeStep(const Problem2D& problem, const StepPlan& plan, size_t k) {
  Slam2DStep step;
  step.pose = plan.order[k];
  step.first_pose = problem.poses[static_cast<size_t>(step.pose)].estimate;
  for (int e : plan.edges[k]) {
    const PoseEdge& edge = problem.edges[static_cast<size_t>(e)];
    step.links.push_back({edge.from, edge.to, edge.measurement, edge.information});
  }
  for (int o : plan.observations[k]) {
    const Observation& obs = problem.observations[static_cast<size_t>(o)];
    step.observations.push_back({obs.point, obs.measurement, obs.information});
  }
  return step;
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

}  // namespace

std::vector<Slam2DStep> RobotSteps(const Problem2D& problem) {
  const StepPlan plan = PlanSteps(problem);
  std::vector<Slam2DStep> steps;
  steps.reserve(plan.order.size());
  for (size_t k = 0; k < plan.order.size(); ++k) steps.push_back(MakeStep(problem, plan, k));
  return steps;
}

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
  const StepPlan plan = PlanSteps(*problem);

  TreemapSummary summary;
  summary.initial_chi2 = Chi2(*problem);
  summary.pose_edges = static_cast<int>(problem->edges.size());
  summary.observations = static_cast<int>(problem->observations.size());
  Slam2DOptions driver_options = options.driver;
  switch (options.marginalize) {
    case TreemapSolveOptions::Marginalize::kAuto:
      driver_options.marginalize_poses = !problem->points.empty() && plan.odometry_only;
      break;
    case TreemapSolveOptions::Marginalize::kYes:
      driver_options.marginalize_poses = true;
      break;
    case TreemapSolveOptions::Marginalize::kNo:
      driver_options.marginalize_poses = false;
      break;
  }
  summary.marginalize_poses = driver_options.marginalize_poses;
  const int gauge = gauges.front() == plan.order.front() ? -1 : gauges.front();
  const SE2 gauge_input = problem->poses[static_cast<size_t>(gauges.front())].estimate;

  Slam2DDriver driver(driver_options);
  for (size_t k = 0; k < plan.order.size(); ++k) {
    const Slam2DStepRecord& record = driver.Step(MakeStep(*problem, plan, k));
    if (options.step_observer) options.step_observer(driver, record);
  }
  summary.steps = static_cast<int>(plan.order.size());
  const Clock::time_point t0 = Clock::now();
  driver.EstimateAll();
  summary.final_estimate_seconds = Seconds(t0, Clock::now());
  WriteBack(driver, gauge, gauge_input, problem);
  summary.incremental_chi2 = Chi2(*problem);
  summary.final_chi2 = summary.incremental_chi2;

  double previous = summary.incremental_chi2;
  for (int pass = 0; pass < options.final_relinearizations; ++pass) {
    const Clock::time_point t1 = Clock::now();
    driver.RelinearizeAll();
    driver.EstimateAll();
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
