#include "check.h"

#include <chrono>
#include <cmath>
#include <sstream>

#include "loopbench/ceres/linear_solve.h"
#include "loopbench/experiments/map_quality.h"
#include "loopbench/model/problem2d_builder.h"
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
    if (!p.seen) p = {TransformPoint(pose, obs.measurement), true};
    observations_.push_back({step.pose, obs.point, obs.measurement, obs.information, 0});
  }
}

Problem2D WorldRecorder::Build() && {
  Problem2DBuilder b("million world (quick mode)");
  const VertexId base = static_cast<VertexId>(poses_.size());
  for (size_t i = 0; i < poses_.size(); ++i) b.AddPose(static_cast<VertexId>(i), poses_[i], 0);
  for (size_t j = 0; j < points_.size(); ++j) {
    if (points_[j].seen) b.AddPoint(base + static_cast<VertexId>(j), points_[j].estimate, 0);
  }
  for (const PoseEdge& e : edges_) b.AddEdge(e.from, e.to, e.measurement, e.information, 0);
  for (const Observation& o : observations_) {
    b.AddObservation(o.pose, base + o.point, o.measurement, o.information, 0);
  }
  return std::move(b).Build();
}

CheckResult CheckAgainstCeres(Slam2DDriver& driver, WorldRecorder&& recorder, const MillionWorld& world,
                              const Options& options) {
  const std::vector<SE2> true_poses = recorder.true_poses();
  Problem2D problem = std::move(recorder).Build();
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
  std::vector<Vector2> dead_reckoning, landmarks;
  for (const PointVertex& p : problem.points) {
    dead_reckoning.push_back(p.estimate);
    landmarks.push_back(driver.LandmarkEstimate(static_cast<int>(p.id - base)));
  }
  Problem2D true_map = problem;
  for (size_t i = 0; i < true_map.poses.size(); ++i) true_map.poses[i].estimate = true_poses[i];
  for (PointVertex& p : true_map.points) p.estimate = world.TrueLandmark(static_cast<int>(p.id - base));
  experiments::QualityOptions q;
  q.progress = "million_loop";
  const std::vector<experiments::QualityCandidate> candidates = {
      {"treemap", landmarks, nullptr}, {"dead_reckoning", dead_reckoning, &problem}};
  j["quality"] = experiments::QualityTable(problem, &true_map, candidates, q, &problem);
  double sum = 0, worst = 0, sum_truth_tm = 0, sum_truth_ceres = 0, sum_dr = 0;
  for (size_t i = 0; i < problem.points.size(); ++i) {
    const PointVertex& p = problem.points[i];
    sum_dr += (dead_reckoning[i] - p.estimate).squaredNorm();
    const int id = static_cast<int>(p.id - base);
    const Vector2 tm = driver.LandmarkEstimate(id), truth = world.TrueLandmark(id);
    const double e = (tm - p.estimate).norm();
    sum += e * e;
    worst = std::max(worst, e);
    sum_truth_tm += (tm - truth).squaredNorm();
    sum_truth_ceres += (p.estimate - truth).squaredNorm();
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
  return s.str();
}

}  // namespace loopbench::million_loop
