// Treemap's fluid relinearisation (Slam2DOptions::relinearize_threshold and relinearize_error,
// docs/treemap.md §1.11): on a loop with a large heading bias in the odometry, the online map after the last
// step is Ceres' nonlinear optimum; with the policy off (frozen linearisations outside the window) it is
// visibly not.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "loopbench/ceres/ground_truth.h"
#include "loopbench/geometry/angles.h"
#include "loopbench/model/problem2d_builder.h"
#include "loopbench/model/residuals.h"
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

// Ceres to full convergence: its default function tolerance (1e-12) stops 1.5e-10 of chi2 short here, a
// few micrometres away.
Problem2D CeresOptimum(const Problem2D& problem) {
  GroundTruthOptions ceres;
  ceres.function_tolerance = ceres.gradient_tolerance = ceres.parameter_tolerance = 0.0;
  Problem2D optimum = problem;
  SolveGroundTruth(ceres, &optimum);
  return optimum;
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
// `error` > 0: the linearisation-error trigger (relinearize_error) instead of the threshold.
PolicyRun Solve(const Problem2D& problem, const Problem2D& optimum, double threshold, int rounds,
                bool two_levels = false, int max_leaves = 0, double error = 0.0, double max_drift = 0.0,
                int step_rounds = 1) {
  Slam2DOptions o;
  o.marginalize_poses = false;
  o.relinearize_threshold = threshold;
  o.relinearize_error = error;
  o.relinearize_max_drift = max_drift;
  o.relinearize_max_leaves = max_leaves;
  o.relinearize_rounds = step_rounds;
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
  const Problem2D optimum = CeresOptimum(problem);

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

// With up to four rounds a step (relinearize_rounds) the map after the last step is the optimum, with no
// round after it; with one round a step it lags a Gauss-Newton iteration behind the last step's data.
TEST(FluidRelinearisation, RoundsInTheStepPutTheLastStepsMapAtTheOptimum) {
  const Problem2D problem = BiasedLoop();
  const Problem2D optimum = CeresOptimum(problem);
  const PolicyRun one = Solve(problem, optimum, 1e-9, 0);
  const PolicyRun four = Solve(problem, optimum, 1e-9, 0, false, 0, 0.0, 0.0, 4);
  EXPECT_GT(one.error, 1e-4);  // 2.5 mm
  EXPECT_LT(four.error, 1e-6);
  EXPECT_GT(four.stats.drift_relinearizations, one.stats.drift_relinearizations);
  std::printf(
      "one round a step: %.3g from the optimum after the last step; four: %.3g (%lld and %lld drift "
      "relinearisations)\n",
      one.error, four.error, static_cast<long long>(one.stats.drift_relinearizations),
      static_cast<long long>(four.stats.drift_relinearizations));
}

// Selective step estimates: the policy sees only the variables they refresh (level 1 and the window), so
// level 0's leaves wait for the full estimate after the last step; then rounds as above reach the optimum.
TEST(FluidRelinearisation, SelectiveEstimatesCheckOnlyTheRefreshedVariables) {
  const Problem2D problem = BiasedLoop();
  const Problem2D optimum = CeresOptimum(problem);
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

// A round misses no leaf: with the error checked on any move (threshold 0), after a round no held leaf's
// linearisation error is above the bound, checked here over every leaf after every step.
TEST(FluidRelinearisation, RoundLeavesNoHeldLeafAboveTheErrorBound) {
  const Problem2D problem = BiasedLoop();
  for (const bool two_levels : {false, true}) {
    Slam2DOptions o;
    o.marginalize_poses = false;
    o.relinearize_error = 1e-3;
    Slam2DDriver driver(o);
    double worst = 0.0;
    for (Step step : RobotSteps(problem)) {
      step.level = two_levels && 2 * step.pose >= kPoses ? 1 : 0;
      driver.Step(step);
      driver.RelinearizeDrifted();  // at the estimate the step just made
      for (int id : driver.treemap().LeafIds()) worst = std::max(worst, driver.LinearizationError(id));
    }
    EXPECT_LE(worst, o.relinearize_error) << "two levels: " << two_levels;
    EXPECT_GT(driver.stats().drift_relinearizations, 0);
    std::printf("%s: largest error after a round %.3g\n", two_levels ? "two levels" : "one level", worst);
  }
}

// ... yet examines only the leaves whose variables moved past their margins since their last look, not
// every held leaf whose variables an estimate wrote (every leaf here: one level, a full estimate a step).
TEST(FluidRelinearisation, RoundExaminesOnlyLeavesThatMayHaveDrifted) {
  const Problem2D problem = BiasedLoop();
  Slam2DOptions o;
  o.marginalize_poses = false;
  o.relinearize_error = 1e-3;
  o.relinearize_threshold = 0.05;
  Slam2DDriver driver(o);
  std::int64_t written = 0;  // held leaves using a variable the last estimate wrote, summed over the rounds
  for (const Step& step : RobotSteps(problem)) {
    written += static_cast<std::int64_t>(driver.treemap().LeafIds().size());
    driver.Step(step);
  }
  const Slam2DStats stats = driver.stats();
  EXPECT_GT(stats.drift_relinearizations, 0);
  EXPECT_LT(stats.drift_checks, 3 * written / 4);  // the map swings at every step of this loop
  std::printf("%lld leaves examined, %lld written to; %lld relinearised\n",
              static_cast<long long>(stats.drift_checks), static_cast<long long>(written),
              static_cast<long long>(stats.drift_relinearizations));
}

// relinearize_max_leaves bounds the work per step; the leaves left over are done in later steps.
TEST(FluidRelinearisation, MaxLeavesBoundsTheWorkPerStep) {
  const Problem2D problem = BiasedLoop();
  const Problem2D optimum = CeresOptimum(problem);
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

TEST(FluidRelinearisation, ErrorTriggerReachesCeresOptimumOnABiasedLoop) {
  const Problem2D problem = BiasedLoop();
  const Problem2D optimum = CeresOptimum(problem);
  const PolicyRun frozen = Solve(problem, optimum, 0.0, 0);
  const PolicyRun fluid = Solve(problem, optimum, 0.0, 3, false, 0, 1e-24);
  EXPECT_LT(fluid.error, 1e-6) << "frozen error " << frozen.error << ", final rounds " << fluid.final_rounds;
  EXPECT_GT(fluid.stats.drift_relinearizations, 0);
  EXPECT_EQ(fluid.stats.relinearizations - fluid.stats.drift_relinearizations, frozen.stats.relinearizations);
  // A coarse bound on the error does less work and ends between the frozen map and the optimum.
  const PolicyRun coarse = Solve(problem, optimum, 0.0, 0, false, 0, 1.0);
  EXPECT_LT(coarse.stats.drift_relinearizations, fluid.stats.drift_relinearizations);
  EXPECT_LT(coarse.error, frozen.error);
  std::printf("error trigger 1e-24: %.3g after %d final rounds, %lld drift relinearisations; 1: %.3g, %lld\n",
              fluid.error, fluid.final_rounds, static_cast<long long>(fluid.stats.drift_relinearizations),
              coarse.error, static_cast<long long>(coarse.stats.drift_relinearizations));
  // Checks spaced by 0.05 m/rad of movement: a leaf is not relinearised before its variables moved that
  // far, so the map ends further from the optimum than with a check on every move, but well short of frozen.
  const PolicyRun spaced = Solve(problem, optimum, 0.05, 3, false, 0, 1e-24);
  EXPECT_LE(spaced.stats.drift_relinearizations, fluid.stats.drift_relinearizations);
  EXPECT_LT(spaced.error, 0.1 * frozen.error);
  std::printf("checks spaced by 0.05: %.3g, %lld drift relinearisations\n", spaced.error,
              static_cast<long long>(spaced.stats.drift_relinearizations));
}

// An error bound too coarse to fire leaves the map frozen; relinearize_max_drift then relinearises what the
// error misses, leaf for leaf as the metric threshold of the same size does.
TEST(FluidRelinearisation, MaxDriftRelinearisesWhatTheErrorMisses) {
  const Problem2D problem = BiasedLoop();
  const Problem2D optimum = CeresOptimum(problem);
  const PolicyRun frozen = Solve(problem, optimum, 0.0, 0);
  const PolicyRun blind = Solve(problem, optimum, 0.0, 3, false, 0, 1e300);
  EXPECT_EQ(blind.stats.drift_relinearizations, 0);
  EXPECT_EQ(blind.error, frozen.error);
  const PolicyRun both = Solve(problem, optimum, 0.0, 3, false, 0, 1e300, 1e-9);
  const PolicyRun metric = Solve(problem, optimum, 1e-9, 3);
  EXPECT_LT(both.error, 1e-6) << "frozen error " << frozen.error;
  EXPECT_EQ(both.stats.drift_relinearizations, metric.stats.drift_relinearizations);
  EXPECT_EQ(both.error, metric.error);
}

// Three hand-made steps, every leaf frozen at its first linearisation (window 0): pose 1 with odometry and a
// landmark, then pose 2 with odometry and a loop link to pose 0 that disagrees by 0.4 rad, so the estimate
// moves away from the leaves' linearisation points.
struct HandMade {
  Slam2DDriver driver{[] {
    Slam2DOptions o;
    o.window = 0;
    o.marginalize_poses = false;
    return o;
  }()};
  SE2 z01{1.0, 0.2, 0.6}, z12{1.2, -0.1, 0.9}, z02{1.0, 1.9, 1.9};
  Vector2 seen{2.0, 1.0};
  Matrix3 edge_info;
  Matrix2 obs_info;
  SE2 x0_pose0, x0_pose1;  // leaf 1's linearisation point
  Vector2 x0_landmark;

  HandMade() {
    edge_info << 50.0, 5.0, 0.0, 5.0, 40.0, 2.0, 0.0, 2.0, 200.0;
    obs_info << 20.0, 3.0, 3.0, 10.0;
    loopbench::Step s0;
    s0.pose = 0;
    s0.first_pose = SE2(0.5, -0.3, 0.2);
    driver.Step(s0);
    x0_pose0 = driver.PoseEstimate(0);
    x0_pose1 = x0_pose0 * z01;
    x0_landmark = TransformPoint(x0_pose1, seen);
    loopbench::Step s1;
    s1.pose = 1;
    s1.links = {{0, 1, z01, edge_info, 0}};
    s1.observations = {{1, 7, seen, obs_info, 0}};
    driver.Step(s1);
    loopbench::Step s2;
    s2.pose = 2;
    s2.links = {{1, 2, z12, edge_info, 0}, {0, 2, z02, edge_info, 0}};
    driver.Step(s2);
  }
  int LeafOfLandmark() const {
    for (int id : driver.treemap().LeafIds()) {
      const std::vector<int>& v = driver.treemap().LeafVariables(id);
      if (std::find(v.begin(), v.end(), driver.LandmarkVariable(7)) != v.end()) return id;
    }
    return -1;
  }
};

// d^T Omega d with d = err(x) - err(x0) - J (x - x0), J by central differences of err at x0.
template <int N, typename Err>
double Excess(const Err& err, const Eigen::Matrix<double, N, 1>& x0, const Eigen::Matrix<double, N, 1>& x,
              const auto& information) {
  const auto e0 = err(x0);
  auto d = (err(x) - e0).eval();
  for (int k = 0; k < N; ++k) {
    Eigen::Matrix<double, N, 1> step = Eigen::Matrix<double, N, 1>::Zero();
    step[k] = 1e-6;
    d -= (err(x0 + step) - err(x0 - step)) / 2e-6 * (x[k] - x0[k]);
  }
  return d.dot(information * d);
}

TEST(LinearizationError, MatchesAnIndependentEvaluationOfTheFrozenLeaf) {
  HandMade h;
  const int leaf = h.LeafOfLandmark();
  ASSERT_GE(leaf, 0);
  using V8 = Eigen::Matrix<double, 8, 1>;
  auto pack = [](const SE2& a, const SE2& b, const Vector2& l) {
    V8 v;
    v << a.x(), a.y(), a.theta(), b.x(), b.y(), b.theta(), l.x(), l.y();
    return v;
  };
  const V8 x0 = pack(h.x0_pose0, h.x0_pose1, h.x0_landmark);
  const V8 x = pack(h.driver.PoseEstimate(0), h.driver.PoseEstimate(1), h.driver.LandmarkEstimate(7));
  auto link = [&](const V8& v) { return PoseEdgeError(SE2(v[0], v[1], v[2]), SE2(v[3], v[4], v[5]), h.z01); };
  auto observation = [&](const V8& v) {
    return ObservationError(SE2(v[3], v[4], v[5]), Vector2(v[6], v[7]), h.seen);
  };
  const double expected = Excess<8>(link, x0, x, h.edge_info) + Excess<8>(observation, x0, x, h.obs_info);
  EXPECT_GT(expected, 1e-3) << "the loop should move the leaf's variables";
  EXPECT_NEAR(h.driver.LinearizationError(leaf), expected, 1e-6 * expected);
  EXPECT_THROW(h.driver.LinearizationError(12345), std::out_of_range);
  std::printf("leaf %d: e %.6g (independent %.6g)\n", leaf, h.driver.LinearizationError(leaf), expected);
}

TEST(LinearizationError, IsZeroRightAfterALinearisation) {
  HandMade h;
  double before = 0.0;
  for (int id : h.driver.treemap().LeafIds()) before = std::max(before, h.driver.LinearizationError(id));
  EXPECT_GT(before, 1e-3);
  h.driver.RelinearizeAll();  // at the current estimate, which does not move before the check
  for (int id : h.driver.treemap().LeafIds()) EXPECT_LT(h.driver.LinearizationError(id), 1e-20) << id;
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
  o.relinearize_max_leaves = 0;
  o.relinearize_rounds = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("relinearize_rounds"), std::string::npos);
}

TEST(FluidRelinearisation, RejectsABadErrorBound) {
  Slam2DOptions o;
  std::string why;
  o.relinearize_error = -1.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("relinearize_error"), std::string::npos) << why;
  o.relinearize_error = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THROW(Slam2DDriver{o}, std::invalid_argument);
  o.relinearize_error = 0.1;
  ASSERT_TRUE(o.IsValid(&why)) << why;
  o.relinearize_max_drift = -1.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("relinearize_max_drift"), std::string::npos) << why;
  o.relinearize_max_drift = 1.0;
  o.relinearize_error = 0.0;  // the drift bound without the error trigger would do nothing
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("relinearize_threshold"), std::string::npos) << why;
  o.relinearize_error = 0.1;
  o.relinearize_threshold = 0.1;  // with an error bound, the threshold spaces the checks
  EXPECT_TRUE(o.IsValid(&why)) << why;
}

}  // namespace
}  // namespace loopbench
