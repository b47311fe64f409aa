#include "check.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "loopbench/ceres/linear_solve.h"
#include "loopbench/experiments/map_quality.h"
#include "loopbench/experiments/run_support.h"
#include "loopbench/model/chi2.h"
#include "loopbench/model/problem2d_builder.h"
#include "loopbench/model/quality.h"
#include "loopbench/treemap/slam2d_driver.h"
#include "million_loop.h"

namespace loopbench::million_loop {

using nlohmann::json;

void WorldRecorder::Add(const MillionStep& step) {
  const SE2 pose = poses_.empty() ? step.true_pose : poses_.back() * step.odometry();
  if (!poses_.empty()) {
    edges_.push_back({step.pose - 1, step.pose, step.odometry(), step.odometry_information(), 0});
  }
  poses_.push_back(pose);
  true_poses_.push_back(step.true_pose);
  for (const Observation& obs : step.observations) {
    if (obs.point >= static_cast<int>(points_.size())) points_.resize(obs.point + 1);
    Point& p = points_[static_cast<size_t>(obs.point)];
    if (p.first_pose < 0) p = {TransformPoint(pose, obs.measurement), step.pose};
    observations_.push_back({step.pose, obs.point, obs.measurement, obs.information, 0});
  }
}

Problem2D WorldRecorder::Build(int steps) const {
  if (steps < 0) steps = this->steps();
  if (steps > this->steps())
    throw std::invalid_argument("million world: the first " + std::to_string(steps) + " steps of " +
                                std::to_string(this->steps()) + " recorded");
  Problem2DBuilder b(steps == this->steps()
                         ? std::string("million world (quick mode)")
                         : "million world (quick mode), the first " + std::to_string(steps) + " steps");
  const VertexId base = static_cast<VertexId>(steps);
  for (int i = 0; i < steps; ++i) b.AddPose(i, poses_[static_cast<size_t>(i)], 0);
  for (size_t j = 0; j < points_.size(); ++j) {
    const Point& p = points_[j];
    if (p.first_pose >= 0 && p.first_pose < steps) b.AddPoint(base + static_cast<VertexId>(j), p.estimate, 0);
  }
  for (const PoseEdge& e : edges_) {
    if (e.to < steps) b.AddEdge(e.from, e.to, e.measurement, e.information, 0);
  }
  for (const Observation& o : observations_) {
    if (o.pose >= steps) break;  // in step order
    b.AddObservation(o.pose, base + o.point, o.measurement, o.information, 0);
  }
  return std::move(b).Build();
}

Problem2D WorldRecorder::Truth(const Problem2D& built, const MillionWorld& world) const {
  Problem2D truth = built;
  const VertexId base = static_cast<VertexId>(built.poses.size());
  for (PoseVertex& p : truth.poses) p.estimate = true_poses_.at(static_cast<size_t>(p.id));
  for (PointVertex& p : truth.points) p.estimate = world.TrueLandmark(static_cast<int>(p.id - base));
  return truth;
}

MapMoment TakeMapMoment(Slam2DDriver& driver, int step, int landmarks) {
  MapMoment m;
  m.step = step;
  const Eigen::VectorXd x = driver.treemap().Estimate();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  m.landmarks.assign(static_cast<size_t>(landmarks), Vector2(nan, nan));
  for (int id = 0; id < landmarks; ++id) {
    const int v = driver.LandmarkVariable(id);
    if (v >= 0 && v + 1 < x.size()) m.landmarks[static_cast<size_t>(id)] = Vector2(x[v], x[v + 1]);
  }
  return m;
}

namespace {

double Rms(const std::vector<Vector2>& a, const std::vector<Vector2>& b, double* worst) {
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const double e = (a[i] - b[i]).norm();
    sum += e * e;
    if (worst) *worst = std::max(*worst, e);
  }
  return a.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(a.size()));
}

// `treemap` (by landmark id) as candidates for the quality table of `problem`, with dead reckoning.
json QualityOf(const Problem2D& problem, const Problem2D& truth, const std::vector<Vector2>& treemap,
               Problem2D* optimum) {
  const VertexId base = static_cast<VertexId>(problem.poses.size());
  std::vector<Vector2> dead_reckoning, landmarks;
  for (const PointVertex& p : problem.points) {
    dead_reckoning.push_back(p.estimate);
    landmarks.push_back(treemap.at(static_cast<size_t>(p.id - base)));
  }
  experiments::QualityOptions q;
  q.progress = "million_loop";
  const std::vector<experiments::QualityCandidate> candidates = {
      {"treemap", landmarks, nullptr}, {"dead_reckoning", dead_reckoning, &problem}};
  return experiments::QualityTable(problem, &truth, candidates, q, optimum);
}

}  // namespace

json JudgeStory(const Problem2D& problem, const Problem2D& optimum, const Problem2D& truth,
                const std::vector<Vector2>& treemap, const std::vector<int>& ids, StoryCheck* check) {
  // The start: the treemap's whole map (the other landmarks free to move from there).
  const VertexId base = static_cast<VertexId>(problem.poses.size());
  std::vector<Vector2> map, estimate, best, true_points;
  for (const PointVertex& p : problem.points) {
    map.push_back(treemap.at(static_cast<size_t>(p.id - base)));
    if (!map.back().allFinite()) return {{"skipped", "the treemap's map is incomplete"}};
  }
  std::vector<int> held;
  for (int id : ids) {
    const int j = problem.FindPoint(base + id);
    if (j < 0 || !treemap.at(static_cast<size_t>(id)).allFinite())
      throw std::logic_error(problem.source + ": start-story landmark " + std::to_string(id) +
                             " is not in the problem or has no estimate");
    held.push_back(j);
    estimate.push_back(treemap[static_cast<size_t>(id)]);
    best.push_back(optimum.points[static_cast<size_t>(j)].estimate);
    true_points.push_back(truth.points[static_cast<size_t>(j)].estimate);
  }
  if (check) check->estimate = estimate, check->optimum = best;
  if (ids.size() < 2) return {{"landmarks", ids.size()}, {"skipped", "fewer than two landmarks"}};
  experiments::QualityOptions q;
  experiments::Progress("million_loop", problem.source + ": the rest given the start story's landmarks");
  GroundTruthRun run;
  const Problem2D profiled = experiments::ProfilePoses(problem, map, q.max_iterations, &run, &held);
  const double chi2 = Chi2(profiled), chi2_star = Chi2(optimum);
  const int dof = 2 * static_cast<int>(ids.size()) - 3;
  double worst = 0, worst_truth = 0;
  const double rms = Rms(estimate, best, &worst), rms_truth = Rms(estimate, true_points, &worst_truth);
  return {{"landmarks", ids.size()},
          {"chi2", chi2},
          {"chi2_star", chi2_star},
          {"delta_chi2", chi2 - chi2_star},
          {"dof", dof},
          {"delta_chi2_per_dof", (chi2 - chi2_star) / dof},
          {"rest_given_story",
           {{"iterations", run.iterations}, {"converged", run.converged}, {"seconds", run.seconds}}},
          {"rms_to_optimum_m", rms},
          {"max_to_optimum_m", worst},
          {"aligned_rms_to_optimum_m", AlignedRms(estimate, best)},
          {"rms_to_truth_m", rms_truth},
          {"max_to_truth_m", worst_truth},
          {"aligned_rms_to_truth_m", AlignedRms(estimate, true_points)},
          {"optimum_rms_to_truth_m", Rms(best, true_points, nullptr)},
          {"optimum_aligned_rms_to_truth_m", AlignedRms(best, true_points)}};
}

namespace {

// The start story before its final loop against the optimum of the steps before it.
StoryCheck CheckBefore(const WorldRecorder& recorder, const MillionWorld& world, const MapMoment& before,
                       const std::vector<int>& ids) {
  const Problem2D prefix = recorder.Build(before.step), truth = recorder.Truth(prefix, world);
  Problem2D optimum = prefix;
  StoryCheck check;
  check.json = {{"steps", before.step},
                {"optimum_of", "the measurements of the steps before (the data the estimate had)"},
                {"data",
                 {{"poses", prefix.poses.size()},
                  {"landmarks", prefix.points.size()},
                  {"observations", prefix.observations.size()}}},
                {"quality", QualityOf(prefix, truth, before.landmarks, &optimum)}};
  check.json["story"] = JudgeStory(prefix, optimum, truth, before.landmarks, ids, &check);
  return check;
}

}  // namespace

CheckResult CheckAgainstCeres(Slam2DDriver& driver, const WorldRecorder& recorder, const MillionWorld& world,
                              const Options& options, const MapMoment& before,
                              const std::vector<int>& before_ids, const std::vector<int>& after_ids) {
  const Problem2D problem = recorder.Build(), true_map = recorder.Truth(problem, world);
  CheckResult result;
  json& j = result.json;
  const VertexId base = static_cast<VertexId>(problem.poses.size());

  // Same linearisation: Ceres on the treemap's final leaves.
  auto t0 = std::chrono::steady_clock::now();
  const LinearSolveResult linear = SolveLeavesWithCeres(driver.Leaves());
  const double linear_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const Eigen::VectorXd treemap = driver.treemap().Estimate();
  double linear_max = 0;
  int compared = 0;
  for (const PointVertex& p : problem.points) {
    const int v = driver.LandmarkVariable(static_cast<int>(p.id - base));
    if (v < 0 || v + 1 >= treemap.size() || std::isnan(treemap[v])) continue;
    for (int k = 0; k < 2; ++k)
      linear_max = std::max(linear_max, std::abs(treemap[v + k] - linear.estimate[v + k]));
    ++compared;
  }
  j["same_linearisation"] = {{"landmarks_compared", compared},
                             {"max_abs_difference_m", linear_max},
                             {"tolerance_m", options.linear_tolerance},
                             {"ceres_seconds", linear_seconds},
                             {"ceres_converged", linear.converged}};

  // The nonlinear optimum and the map's quality (loopbench/experiments/map_quality.h): Ceres to convergence
  // from the lower of the treemap's landmarks with every pose refitted to them (the treemap dropped most
  // poses) and dead reckoning (kilometres of open chain between revisits).
  std::vector<Vector2> landmarks(static_cast<size_t>(world.stats().landmarks));
  for (const PointVertex& p : problem.points) {
    const int id = static_cast<int>(p.id - base);
    landmarks.at(static_cast<size_t>(id)) = driver.LandmarkEstimate(id);
  }
  Problem2D optimum = problem;
  j["quality"] = QualityOf(problem, true_map, landmarks, &optimum);
  double sum = 0, worst = 0, sum_truth_tm = 0, sum_truth_ceres = 0, sum_dr = 0;
  for (size_t i = 0; i < problem.points.size(); ++i) {
    const Vector2& best = optimum.points[i].estimate;
    sum_dr += (problem.points[i].estimate - best).squaredNorm();
    const int id = static_cast<int>(problem.points[i].id - base);
    const Vector2 tm = landmarks[static_cast<size_t>(id)], truth = world.TrueLandmark(id);
    const double e = (tm - best).norm();
    sum += e * e;
    worst = std::max(worst, e);
    sum_truth_tm += (tm - truth).squaredNorm();
    sum_truth_ceres += (best - truth).squaredNorm();
  }
  const double n = std::max<double>(1.0, static_cast<double>(problem.points.size()));
  const double rms = std::sqrt(sum / n), rms_dr = std::sqrt(sum_dr / n);
  j["nonlinear_optimum"] = {{"ceres", j["quality"]["optimum"]},
                            {"landmarks", problem.points.size()},
                            {"rms_landmark_difference_m", rms},
                            {"max_landmark_difference_m", worst},
                            {"dead_reckoning_rms_landmark_difference_m", rms_dr},
                            {"tolerance_rms_m", options.optimum_fraction * rms_dr},
                            {"treemap_rms_error_vs_truth_m", std::sqrt(sum_truth_tm / n)},
                            {"ceres_rms_error_vs_truth_m", std::sqrt(sum_truth_ceres / n)}};
  result.passed =
      compared > 0 && linear_max <= options.linear_tolerance && rms <= options.optimum_fraction * rms_dr;
  j["passed"] = result.passed;

  // The start story: after the run against this optimum, before its final loop against the optimum of the
  // data seen by then (figure (c)).
  if (!after_ids.empty()) {
    result.after.json = {
        {"steps", problem.poses.size()},
        {"optimum_of", "every measurement"},
        {"story", JudgeStory(problem, optimum, true_map, landmarks, after_ids, &result.after)}};
    j["start_story"]["after"] = result.after.json;
  }
  if (before.step > 0 && !before_ids.empty()) {
    result.before = CheckBefore(recorder, world, before, before_ids);
    j["start_story"]["before"] = result.before.json;
  }
  return result;
}

std::string CheckSummary(const json& c) {
  std::ostringstream s;
  const json& l = c["same_linearisation"];
  const json& n = c["nonlinear_optimum"];
  s << "\nCeres check (" << (c["passed"].get<bool>() ? "PASSED" : "FAILED") << "):\n"
    << "  same linearisation: max landmark difference " << l["max_abs_difference_m"].get<double>()
    << " m over " << l["landmarks_compared"] << " landmarks (tolerance " << l["tolerance_m"].get<double>()
    << " m)\n"
    << "  nonlinear optimum: RMS landmark difference " << n["rms_landmark_difference_m"].get<double>()
    << " m, max " << n["max_landmark_difference_m"].get<double>() << " m (tolerance RMS "
    << n["tolerance_rms_m"].get<double>() << " m; dead reckoning "
    << n["dead_reckoning_rms_landmark_difference_m"].get<double>() << " m)\n"
    << "  vs truth: treemap " << n["treemap_rms_error_vs_truth_m"].get<double>() << " m RMS, Ceres "
    << n["ceres_rms_error_vs_truth_m"].get<double>() << " m RMS\n";
  const json& q = c["quality"];
  if (!q.contains("optimum")) return s.str();
  s << "\nMap quality against the optimum (chi2* " << q["optimum"]["chi2_star"].get<double>()
    << "; landmarks: every pose refitted to the map's landmarks, dof_L = 2 n - 3):\n";
  for (const json& row : q["rows"]) {
    if (!row.contains("landmarks_only")) continue;
    const json& lo = row["landmarks_only"];
    s << "  " << row["engine"].get<std::string>() << ": delta chi2 " << lo["delta_chi2"].get<double>()
      << ", per dof_L " << lo["delta_chi2_per_dof"].get<double>() << ", aligned landmark RMS to the optimum "
      << lo["rms_to_optimum_m"].get<double>() << " m, to the truth " << lo["rms_to_truth_m"].get<double>()
      << " m";
    if (row["full"].is_object())
      s << "; every pose: delta chi2 " << row["full"]["delta_chi2"].get<double>() << ", per dof "
        << row["full"]["delta_chi2_per_dof"].get<double>();
    s << "\n";
  }
  if (!c.contains("start_story")) return s.str();
  s << "\nThe start story against the optimum (its landmarks held, the rest re-estimated; dof = 2 n - 3):\n";
  for (const auto& [when, story] : c["start_story"].items()) {
    const json& st = story["story"];
    if (!st.contains("delta_chi2")) continue;
    s << "  " << when << " (optimum of the first " << story["steps"].get<int>()
      << " steps): " << st["landmarks"].get<int>() << " landmarks, delta chi2 "
      << st["delta_chi2"].get<double>() << ", per dof " << st["delta_chi2_per_dof"].get<double>()
      << ", RMS to the optimum " << st["rms_to_optimum_m"].get<double>() << " m (aligned "
      << st["aligned_rms_to_optimum_m"].get<double>() << " m), to the truth "
      << st["rms_to_truth_m"].get<double>() << " m (aligned " << st["aligned_rms_to_truth_m"].get<double>()
      << " m)\n";
  }
  return s.str();
}

}  // namespace loopbench::million_loop
