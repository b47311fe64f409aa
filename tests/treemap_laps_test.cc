// Treemap on a small world driven again and again: the optimiser's joins (docs/treemap.md §1.9) keep the
// tree with the map, and the estimate stays the exact solve of the tree's own leaves.

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "loopbench/model/step.h"
#include "loopbench/testing/dense_reference.h"
#include "loopbench/treemap/slam2d_driver.h"

namespace loopbench {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A robot driving `laps` times round a circle of radius 5 m (poses_per_lap poses per lap), seeing the 96
// markers on two rings (4 m and 6 m) within 2.5 m, with noisy odometry and observations.
std::vector<Step> CircleLaps(int laps, int poses_per_lap, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<Vector2> markers;
  for (int i = 0; i < 48; ++i) {
    const double a = 2 * kPi * i / 48;
    markers.emplace_back(4.0 * std::cos(a), 4.0 * std::sin(a));
    markers.emplace_back(6.0 * std::cos(a + 0.1), 6.0 * std::sin(a + 0.1));
  }
  auto truth = [&](int k) {
    const double a = 2 * kPi * k / poses_per_lap;
    return SE2(5.0 * std::cos(a), 5.0 * std::sin(a), a + kPi / 2);
  };
  std::vector<Step> steps;
  std::vector<int> landmark_id(markers.size(), -1);
  int landmarks = 0;
  for (int k = 0; k < laps * poses_per_lap + 1; ++k) {
    Step step;
    step.pose = k;
    if (k == 0) {
      step.first_pose = truth(0);
    } else {
      const SE2 odometry = Between(truth(k - 1), truth(k));
      PoseEdge e;
      e.from = k - 1, e.to = k;
      e.measurement = SE2(odometry.x() + 0.01 * noise(rng), odometry.y() + 0.01 * noise(rng),
                          odometry.theta() + 0.002 * noise(rng));
      e.information = Vector3(1e4, 1e4, 2.5e5).asDiagonal();
      step.links.push_back(e);
    }
    for (size_t m = 0; m < markers.size(); ++m) {
      const Vector2 local = InverseTransformPoint(truth(k), markers[m]);
      if (local.norm() > 2.5) continue;
      if (landmark_id[m] < 0) landmark_id[m] = landmarks++;
      Observation o;
      o.pose = k, o.point = landmark_id[m];
      o.measurement = local + 0.02 * Vector2(noise(rng), noise(rng));
      o.information = 2500.0 * Matrix2::Identity();
      step.observations.push_back(o);
    }
    steps.push_back(step);
  }
  return steps;
}

struct LapStats {
  int leaves = 0;
  int largest_node = 0;  // k: the most variables stacked at one node during the lap
};

// Drives the laps, checking after every step that Optimize() does not raise the worst-case cost and, at
// the end of laps 2 and 5, that the estimate is the dense solve of the driver's own leaves.
std::vector<LapStats> Drive(bool sparsify, bool filter_revisits = false,
                            Slam2DStats* driver_stats = nullptr) {
  const int laps = 5, per_lap = 150;
  Slam2DOptions options;
  options.optimize = false;  // Optimize() is called below, between the cost checks
  options.sparsify = sparsify;
  options.sparsification_distance = 2.0;
  options.filter_revisits = filter_revisits;
  options.settle_steps = per_lap / 2;
  Slam2DDriver driver(options);
  std::vector<LapStats> stats(laps);
  const std::vector<Step> steps = CircleLaps(laps, per_lap, 11);
  for (size_t k = 0; k < steps.size(); ++k) {
    driver.Step(steps[k]);
    Treemap& tree = driver.treemap();
    const double before = tree.WorstCaseCost();
    tree.Optimize();
    EXPECT_LE(tree.WorstCaseCost(), before) << "step " << k;
    const int lap = k == 0 ? 0 : static_cast<int>((k - 1) / per_lap);
    const TreemapStats s = tree.stats();
    stats[lap].leaves = s.leaves;
    stats[lap].largest_node = std::max(stats[lap].largest_node, s.largest_node);
    if (k % per_lap == 0 && (lap == 1 || lap == 4) && k > 0) {
      const Eigen::VectorXd x = tree.Estimate();
      const Eigen::VectorXd expected = SolveDense(driver.Leaves()).estimate;
      EXPECT_EQ(x.size(), expected.size());
      for (Eigen::Index v = 0; v < std::min(x.size(), expected.size()); ++v) {
        if (std::isnan(expected[v])) continue;  // dropped
        EXPECT_NEAR(x[v], expected[v], 1e-9 * (1.0 + std::abs(expected[v]))) << "variable " << v;
      }
    }
  }
  if (driver_stats != nullptr) *driver_stats = driver.stats();
  return stats;
}

std::string Describe(const std::vector<LapStats>& laps) {
  std::string text;
  for (size_t lap = 0; lap < laps.size(); ++lap) {
    text += "lap " + std::to_string(lap + 1) + ": " + std::to_string(laps[lap].leaves) + " leaves, k " +
            std::to_string(laps[lap].largest_node) + "\n";
  }
  return text;
}

TEST(TreemapLaps, SparsifiedTreeStaysWithTheMapAndExact) {
  const std::vector<LapStats> laps = Drive(true);
  EXPECT_LE(laps[4].leaves, 1.25 * laps[1].leaves) << Describe(laps);
  EXPECT_LE(laps[4].largest_node, 1.25 * laps[1].largest_node) << Describe(laps);
}

// With the revisit filter the tree keeps lap 2's couplings: the leaves and k stay, as sparsified alone, and
// the filter is seen to drop measurements.
TEST(TreemapLaps, RevisitFilterKeepsTheTreeAndStaysExact) {
  Slam2DStats stats;
  const std::vector<LapStats> laps = Drive(true, true, &stats);
  EXPECT_LE(laps[4].leaves, 1.25 * laps[1].leaves) << Describe(laps);
  EXPECT_LE(laps[4].largest_node, 1.25 * laps[1].largest_node) << Describe(laps);
  EXPECT_GT(stats.revisit_observations_dropped + stats.revisit_links_dropped, 0);
}

TEST(TreemapLaps, RevisitFilterNeedsSparsification) {
  Slam2DOptions options;
  options.filter_revisits = true;
  std::string why;
  EXPECT_FALSE(options.IsValid(&why));
  EXPECT_NE(why.find("filter_revisits needs sparsify"), std::string::npos) << why;
  options.sparsify = true;
  options.settle_steps = -1;
  EXPECT_FALSE(options.IsValid(&why));
  EXPECT_NE(why.find("settle_steps"), std::string::npos) << why;
}

// Without sparsification the leaf count stays too, but k does not: each lap leaves a pose shared by the
// two leaves where the path crosses from one to the other, which only a join of those two leaves could
// drop exactly (docs/treemap.md §1.9).
TEST(TreemapLaps, DefaultTreeKeepsItsLeavesAndStaysExact) {
  const std::vector<LapStats> laps = Drive(false);
  EXPECT_LE(laps[4].leaves, 1.25 * laps[1].leaves) << Describe(laps);
}

}  // namespace
}  // namespace loopbench
