#include "check.h"

#include <chrono>
#include <cmath>
#include <sstream>

#include "loopbench/ceres/ground_truth.h"
#include "loopbench/ceres/linear_solve.h"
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

CheckResult CheckAgainstCeres(Slam2DDriver& driver, Problem2D problem, const MillionWorld& world,
                              const Options& options) {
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

  std::vector<Vector2> dead_reckoning;
  for (const PointVertex& p : problem.points) dead_reckoning.push_back(p.estimate);
  // Nonlinear optimum, started from the treemap's estimates (dropped poses at their last estimate): from
  // dead reckoning (kilometres of open chain between revisits) Ceres needs far more than 200 iterations.
  for (PoseVertex& p : problem.poses) p.estimate = driver.PoseEstimate(static_cast<int>(p.id));
  for (PointVertex& p : problem.points) p.estimate = driver.LandmarkEstimate(static_cast<int>(p.id - base));
  GroundTruthOptions g;
  g.initialisations = {Initialisation::kFile};
  const GroundTruthSummary gt = SolveGroundTruth(g, &problem);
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
  j["nonlinear_optimum"] = {{"ceres", ToJson(gt)},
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
  return s.str();
}

}  // namespace loopbench::million_loop
