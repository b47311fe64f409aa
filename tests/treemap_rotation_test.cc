// Exact rotation of joined leaves (Slam2DOptions::rotate_joined_threshold, docs/treemap.md §1.11): with old
// poses marginalised by joins, the leaves keep no raw measurements, so only rotating them brings the online
// map of the generated building near Ceres' optimum; the estimate stays the exact solve of the tree's leaves.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "loopbench/ceres/ground_truth.h"
#include "loopbench/model/quality.h"
#include "loopbench/model/step.h"
#include "loopbench/sim/building.h"
#include "loopbench/testing/dense_reference.h"
#include "loopbench/treemap/slam2d_driver.h"

namespace loopbench {
namespace {

struct PolicyResult {
  double landmark_rms = 0.0;  // to the optimum, m
  double aligned_rms = 0.0;   // the same after the rigid motion that fits the map best onto the optimum
  std::int64_t rotated = 0;
  double dense_difference = 0.0;  // largest |treemap - dense solve of the same leaves|
  int most_in_a_step = 0;
  int most_fits_in_a_step = 0;
  std::size_t leaf_bytes = 0;  // the leaves' rows at the end (joined leaves free theirs once factored)
};

PolicyResult Drive(const std::vector<Step>& steps, const Problem2D& optimum, double rotate, bool dense,
                   int cap = 0, int fits = 0) {
  Slam2DOptions o;  // landmark SLAM defaults: old poses marginalised by joins
  o.rotate_joined_threshold = rotate;
  o.rotate_max_leaves = cap;
  o.rotate_checks_per_step = fits;
  o.record_tree_stats = false;
  Slam2DDriver driver(o);
  for (const Step& step : steps) driver.Step(step);
  driver.EstimateAll();
  PolicyResult run;
  for (size_t j = 0; j < optimum.points.size(); ++j) {
    run.landmark_rms +=
        (driver.LandmarkEstimate(static_cast<int>(j)) - optimum.points[j].estimate).squaredNorm();
  }
  run.landmark_rms = std::sqrt(run.landmark_rms / static_cast<double>(optimum.points.size()));
  std::vector<Vector2> map, best;
  for (size_t j = 0; j < optimum.points.size(); ++j) {
    map.push_back(driver.LandmarkEstimate(static_cast<int>(j)));
    best.push_back(optimum.points[j].estimate);
  }
  run.aligned_rms = AlignedRms(map, best);
  run.rotated = driver.stats().rotated_leaves;
  run.leaf_bytes = driver.treemap().stats().leaf_bytes;
  for (const Slam2DStepRecord& r : driver.trace()) {
    run.most_in_a_step = std::max(run.most_in_a_step, r.rotated_leaves);
    run.most_fits_in_a_step = std::max(run.most_fits_in_a_step, r.rotation_fits);
  }
  if (dense) {
    const Eigen::VectorXd x = driver.treemap().Estimate();
    const Eigen::VectorXd y = SolveDense(driver.Leaves()).estimate;
    for (Eigen::Index v = 0; v < x.size(); ++v) {
      if (!std::isnan(x[v])) run.dense_difference = std::max(run.dense_difference, std::abs(x[v] - y[v]));
    }
  }
  return run;
}

TEST(JoinedLeafRotation, BringsTheMarginalisedBuildingMapNearTheOptimum) {
  const BuildingWorld world = GenerateBuilding(BuildingOptions{});
  Problem2D optimum = world.problem;
  ASSERT_TRUE(SolveGroundTruth(GroundTruthOptions{}, &optimum).best().converged);

  const std::vector<Step> steps = RobotSteps(world.problem);
  const PolicyResult frozen = Drive(steps, optimum, 0.0, false);
  const PolicyResult rotated = Drive(steps, optimum, 0.01, true);
  std::printf(
      "landmarks to the optimum, RMS: frozen %.4f m, rotated %.4f m (%lld rotations); aligned %.4f m, %.4f "
      "m\n",
      frozen.landmark_rms, rotated.landmark_rms, static_cast<long long>(rotated.rotated), frozen.aligned_rms,
      rotated.aligned_rms);
  EXPECT_EQ(frozen.rotated, 0);
  EXPECT_GT(rotated.rotated, 0);
  EXPECT_LT(rotated.landmark_rms, frozen.landmark_rms / 3);
  EXPECT_LT(rotated.dense_difference, 1e-9);
  // A rotated joined leaf frees its rows again once factored, as it did before it turned.
  EXPECT_LT(rotated.leaf_bytes, 1.5 * static_cast<double>(frozen.leaf_bytes))
      << "frozen " << frozen.leaf_bytes << " bytes";

  // A cap bounds the rotations a step; the rest follow in later steps.
  const PolicyResult capped = Drive(steps, optimum, 0.01, false, 3);
  EXPECT_GT(rotated.most_in_a_step, 3);
  EXPECT_EQ(capped.most_in_a_step, 3);
  EXPECT_LT(capped.landmark_rms, frozen.landmark_rms / 2);
  std::printf("capped at 3: %.4f m (%lld rotations)\n", capped.landmark_rms,
              static_cast<long long>(capped.rotated));

  // Fitting at most 8 joined leaves a step, in turn, bounds the checks and still reaches every leaf.
  const PolicyResult in_turn = Drive(steps, optimum, 0.01, true, 0, 8);
  EXPECT_GT(rotated.most_fits_in_a_step, 8);
  EXPECT_EQ(in_turn.most_fits_in_a_step, 8);
  EXPECT_LT(in_turn.landmark_rms, frozen.landmark_rms / 3);
  EXPECT_LT(in_turn.dense_difference, 1e-9);
  std::printf("8 fits a step: %.4f m (%lld rotations)\n", in_turn.landmark_rms,
              static_cast<long long>(in_turn.rotated));
}

TEST(JoinedLeafRotation, WorksWhenTheFirstStepObservesNothing) {
  // The first step's leaf is then the prior alone, and it becomes the gauge leaf that is never joined.
  const BuildingWorld world = GenerateBuilding(BuildingOptions{});
  Problem2D optimum = world.problem;
  ASSERT_TRUE(SolveGroundTruth(GroundTruthOptions{}, &optimum).best().converged);
  std::vector<Step> steps = RobotSteps(world.problem);
  ASSERT_FALSE(steps.front().observations.empty());
  steps.front().observations.clear();
  const PolicyResult frozen = Drive(steps, optimum, 0.0, false);
  const PolicyResult rotated = Drive(steps, optimum, 0.01, true);
  std::printf("first step blind, aligned RMS: frozen %.4f m, rotated %.4f m (%lld rotations)\n",
              frozen.aligned_rms, rotated.aligned_rms, static_cast<long long>(rotated.rotated));
  EXPECT_GT(rotated.rotated, 0);
  EXPECT_LT(rotated.aligned_rms, frozen.aligned_rms / 3);
  EXPECT_LT(rotated.dense_difference, 1e-9);
}

TEST(JoinedLeafRotation, FitsOnlyLeavesTheLastEstimateWroteWhole) {
  // With several levels the step estimate covers the current one only, so only the joined leaves whose
  // positions the last estimate wrote whole are fitted. The building told as two levels, switched every
  // 400 steps: rotation still brings the map closer to the optimum (here the rule skips leaves that would
  // have helped; on the multi-story million worlds it is what keeps rotation from doing harm, measured
  // in docs/treemap.md §1.11, too slow for a test).
  const BuildingWorld world = GenerateBuilding(BuildingOptions{});
  Problem2D optimum = world.problem;
  ASSERT_TRUE(SolveGroundTruth(GroundTruthOptions{}, &optimum).best().converged);
  std::vector<Step> steps = RobotSteps(world.problem);
  for (size_t k = 0; k < steps.size(); ++k) steps[k].level = static_cast<int>(k / 400 % 2);
  const PolicyResult frozen = Drive(steps, optimum, 0.0, false);
  const PolicyResult rotated = Drive(steps, optimum, 0.01, true, 0, 16);
  std::printf("two levels, aligned RMS: frozen %.4f m, rotated %.4f m (%lld rotations)\n", frozen.aligned_rms,
              rotated.aligned_rms, static_cast<long long>(rotated.rotated));
  EXPECT_GT(rotated.rotated, 0);
  EXPECT_LT(rotated.aligned_rms, 0.8 * frozen.aligned_rms);
  EXPECT_LT(rotated.dense_difference, 1e-9);
}

TEST(JoinedLeafRotation, RejectsANegativeThreshold) {
  Slam2DOptions o;
  o.rotate_joined_threshold = -0.1;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("rotate_joined_threshold"), std::string::npos);
  EXPECT_THROW(Slam2DDriver{o}, std::invalid_argument);
  o.rotate_joined_threshold = 0.1;
  o.rotate_checks_per_step = -1;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("rotate_checks_per_step"), std::string::npos);
}

}  // namespace
}  // namespace loopbench
