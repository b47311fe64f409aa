// Treemap's fluid relinearisation (Slam2DOptions::relinearize_threshold, docs/treemap.md §1.11): on a loop
// with a large heading bias in the odometry, the online map after the last step is Ceres' nonlinear optimum;
// with the policy off (frozen linearisations outside the window) it is visibly not.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "loopbench/ceres/ground_truth.h"
#include "loopbench/geometry/angles.h"
#include "loopbench/model/problem2d_builder.h"
#include "loopbench/treemap/slam2d_driver.h"
#include "test_problems.h"

namespace loopbench {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr int kPerLap = 40;  // poses per lap of the circle
constexpr int kPoses = 50;   // a lap and a quarter: the loop closes, then the policy goes on for 10 steps

// Poses on a circle of radius 5 m, 16 landmarks on a ring of 8 m, each seen within 4.5 m (2 or 3 a pose).
// The odometry's heading is biased by 0.05 rad a step (2 rad a lap, 2.5 sigma), so the optimum bends the
// dead-reckoned path back round the landmarks, mostly when the loop closes. File estimates: dead reckoning.
Problem2D BiasedLoop() {
  Problem2DBuilder b("biased loop");
  auto truth = [](int k) {
    const double phi = 2 * kPi * k / kPerLap;
    return SE2(5.0 * std::cos(phi), 5.0 * std::sin(phi), phi + kPi / 2);
  };
  Matrix3 odometry_info = Matrix3::Zero();
  odometry_info.diagonal() << 100.0, 100.0, 400.0;
  const Matrix2 observation_info = 10.0 * Matrix2::Identity();
  std::vector<Vector2> landmarks;
  for (int j = 0; j < 16; ++j) {
    const double phi = 2 * kPi * (j + 0.5) / 16;
    landmarks.emplace_back(8.0 * std::cos(phi), 8.0 * std::sin(phi));
  }
  std::vector<SE2> dead_reckoning = {truth(0)};
  std::vector<SE2> odometry;
  for (int k = 1; k < kPoses; ++k) {
    const SE2 z = Inverse(truth(k - 1)) * truth(k);
    odometry.emplace_back(z.x() + 0.01 * std::sin(k), z.y(), z.theta() + 0.05);
    dead_reckoning.push_back(dead_reckoning.back() * odometry.back());
  }
  for (int k = 0; k < kPoses; ++k) b.AddPose(k, dead_reckoning[static_cast<size_t>(k)], 0);
  std::vector<bool> placed(landmarks.size(), false);
  for (int k = 0; k < kPoses; ++k) {
    if (k > 0) b.AddEdge(k - 1, k, odometry[static_cast<size_t>(k - 1)], odometry_info, 0);
    for (size_t j = 0; j < landmarks.size(); ++j) {
      const Vector2 z = TransformPoint(Inverse(truth(k)), landmarks[j]);
      if (z.norm() > 4.5) continue;
      const double jd = static_cast<double>(j);
      const Vector2 noisy = z + 0.01 * Vector2(std::cos(3.0 * k + jd), std::sin(5.0 * k - jd));
      const int id = kPoses + static_cast<int>(j);
      if (!placed[j]) b.AddPoint(id, TransformPoint(dead_reckoning[static_cast<size_t>(k)], noisy), 0);
      placed[j] = true;
      b.AddObservation(k, id, noisy, observation_info, 0);
    }
  }
  return std::move(b).Build();
}

struct PolicyRun {
  double error = 0.0;  // largest difference to the optimum: position (m), heading (rad), landmark (m)
  int final_rounds = 0;
  int most_in_a_step = 0;  // drift relinearisations
  Slam2DStats stats;
};

// Feeds the loop to the driver (every pose kept, no sparsification) and compares its online map with
// Ceres' optimum. After the last step, at most `rounds` more policy rounds (what a step does: relinearise
// the drifted leaves, Update, full estimate), no final batch passes. With `two_levels`, the second half of
// the poses (and what they first see) is level 1, so the steps there estimate only level 1 and the window.
PolicyRun Solve(const Problem2D& problem, const Problem2D& optimum, double threshold, int rounds,
                bool two_levels = false, int max_leaves = 0) {
  Slam2DOptions o;
  o.marginalize_poses = false;
  o.relinearize_threshold = threshold;
  o.relinearize_max_leaves = max_leaves;
  Slam2DDriver driver(o);
  for (Step step : RobotSteps(problem)) {
    step.level = two_levels && 2 * step.pose >= kPoses ? 1 : 0;
    driver.Step(step);
  }
  PolicyRun run;
  while (run.final_rounds < rounds && driver.RelinearizeDrifted() > 0) {
    driver.treemap().Update();
    driver.EstimateAll();
    ++run.final_rounds;
  }
  for (size_t i = 0; i < optimum.poses.size(); ++i) {
    const SE2 x = driver.PoseEstimate(static_cast<int>(i)), y = optimum.poses[i].estimate;
    run.error = std::max({run.error, (x.translation() - y.translation()).norm(),
                          std::abs(NormalizeAngle(x.theta() - y.theta()))});
  }
  for (size_t j = 0; j < optimum.points.size(); ++j) {
    run.error = std::max(run.error,
                         (driver.LandmarkEstimate(static_cast<int>(j)) - optimum.points[j].estimate).norm());
  }
  run.stats = driver.stats();
  for (const Slam2DStepRecord& r : driver.trace()) {
    run.most_in_a_step = std::max(run.most_in_a_step, r.drift_relinearized);
  }
  return run;
}

TEST(FluidRelinearisation, OnlineMapEqualsCeresOptimumOnABiasedLoop) {
  const Problem2D problem = BiasedLoop();
  ASSERT_EQ(problem.points.size(), 16u);
  // Ceres to full convergence: its default function tolerance (1e-12) stops 1.5e-10 of chi2 short here,
  // a few micrometres away.
  GroundTruthOptions ceres;
  ceres.function_tolerance = ceres.gradient_tolerance = ceres.parameter_tolerance = 0.0;
  Problem2D optimum = problem;
  SolveGroundTruth(ceres, &optimum);

  const PolicyRun frozen = Solve(problem, optimum, 0.0, 0);
  EXPECT_GT(frozen.error, 0.5) << "the frozen map should be visibly bent";  // 1.16
  EXPECT_EQ(frozen.stats.drift_relinearizations, 0);

  const PolicyRun fluid = Solve(problem, optimum, 1e-9, 3);
  EXPECT_LT(fluid.error, 1e-6) << "frozen error " << frozen.error << ", final rounds " << fluid.final_rounds;
  EXPECT_GT(fluid.stats.drift_relinearizations, 0);
  EXPECT_EQ(fluid.stats.relinearizations - fluid.stats.drift_relinearizations,
            frozen.stats.relinearizations);  // the window's share is the same
  std::printf(
      "frozen: %.3g m/rad from the optimum; fluid (1e-9): %.3g after %d final rounds, %lld drift "
      "relinearisations\n",
      frozen.error, fluid.error, fluid.final_rounds,
      static_cast<long long>(fluid.stats.drift_relinearizations));

  // A coarse threshold does less work and ends near, not at, the optimum.
  const PolicyRun coarse = Solve(problem, optimum, 1e-2, 3);
  EXPECT_LT(coarse.stats.drift_relinearizations, fluid.stats.drift_relinearizations);
  EXPECT_LT(coarse.error, frozen.error);
  std::printf("coarse (1e-2): %.3g, %lld drift relinearisations\n", coarse.error,
              static_cast<long long>(coarse.stats.drift_relinearizations));
}

// Selective step estimates: the policy sees only the variables they refresh (level 1 and the window), so
// level 0's leaves wait for the full estimate after the last step; then rounds as above reach the optimum.
TEST(FluidRelinearisation, SelectiveEstimatesCheckOnlyTheRefreshedVariables) {
  const Problem2D problem = BiasedLoop();
  GroundTruthOptions ceres;
  ceres.function_tolerance = ceres.gradient_tolerance = ceres.parameter_tolerance = 0.0;
  Problem2D optimum = problem;
  SolveGroundTruth(ceres, &optimum);
  const PolicyRun one = Solve(problem, optimum, 1e-9, 0);
  const PolicyRun two = Solve(problem, optimum, 1e-9, 0, /*two_levels=*/true);
  EXPECT_GT(two.stats.drift_relinearizations, 0);
  EXPECT_LT(two.stats.drift_relinearizations, one.stats.drift_relinearizations);
  const PolicyRun settled = Solve(problem, optimum, 1e-9, 10, /*two_levels=*/true);
  EXPECT_LT(settled.error, 1e-6) << "after " << settled.final_rounds << " final rounds";
  std::printf("two levels: %lld drift relinearisations (one level %lld); %d final rounds to %.3g\n",
              static_cast<long long>(two.stats.drift_relinearizations),
              static_cast<long long>(one.stats.drift_relinearizations), settled.final_rounds, settled.error);
}

// relinearize_max_leaves bounds the work per step; the leaves left over are done in later steps.
TEST(FluidRelinearisation, MaxLeavesBoundsTheWorkPerStep) {
  const Problem2D problem = BiasedLoop();
  GroundTruthOptions ceres;
  ceres.function_tolerance = ceres.gradient_tolerance = ceres.parameter_tolerance = 0.0;
  Problem2D optimum = problem;
  SolveGroundTruth(ceres, &optimum);
  const PolicyRun all = Solve(problem, optimum, 1e-9, 0);
  const PolicyRun capped = Solve(problem, optimum, 1e-9, 0, false, 8);
  const PolicyRun frozen = Solve(problem, optimum, 0.0, 0);
  EXPECT_GT(all.most_in_a_step, 8);
  EXPECT_EQ(capped.most_in_a_step, 8);
  EXPECT_LT(capped.error, 0.1 * frozen.error);
  const PolicyRun settled = Solve(problem, optimum, 1e-9, 40, false, 8);
  EXPECT_LT(settled.error, 1e-6) << "after " << settled.final_rounds << " final rounds";
  std::printf("capped at 8: %.3g after the last step (frozen %.3g), %.3g after %d rounds\n", capped.error,
              frozen.error, settled.error, settled.final_rounds);
}

TEST(FluidRelinearisation, RejectsANegativeThreshold) {
  Slam2DOptions o;
  o.relinearize_threshold = -1.0;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("relinearize_threshold"), std::string::npos);
  o.relinearize_threshold = 0.1;
  o.relinearize_max_leaves = -1;
  EXPECT_FALSE(o.IsValid(&why));
}

}  // namespace
}  // namespace loopbench
