// experiments/olson2007: the batch-every-k method (a gn solve of the data so far every k poses, dead
// reckoning in between) against Ceres' optimum of each prefix, and Run's result for every method.

#include "olson2007.h"

#include <cmath>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "loopbench/ceres/ground_truth.h"
#include "loopbench/io/g2o.h"
#include "loopbench/model/chi2.h"
#include "loopbench/sim/small_world.h"
#include "online.h"

namespace loopbench {
namespace {

SmallWorld World() {
  SmallWorldOptions o;
  o.poses = 200;
  o.seed = 3;
  return GenerateSmallWorld(o);
}

// chi2 of the prefix problem at these poses (by rank).
double Chi2At(const Problem2D& full, const std::vector<SE2>& x) {
  Problem2D p = olson2007::Prefix(full, static_cast<int>(x.size()));
  for (size_t r = 0; r < x.size(); ++r) p.poses[r].estimate = x[r];
  return Chi2(p);
}

// Right after each solve (every 20th pose) the estimate is at the prefix optimum, which Ceres finds here from
// the true poses (not from the method's start); in between, the solved poses stay put and each new pose is
// its odometry composed onto the one before.
TEST(Olson2007BatchEveryK, IsAtCeresOptimumAfterEachSolveAndDeadReckonsBetween) {
  const SmallWorld world = World();
  const Problem2D& full = world.problem;
  const std::vector<int> by_rank = full.PosesById();
  const std::unique_ptr<olson2007::OnlineMethod> method = olson2007::MakeBatchEveryK(20);
  const olson2007::OnlineRun run = olson2007::Feed(full, 10, method.get());
  ASSERT_EQ(run.checkpoints.size(), 20u);
  int solves_with_loops = 0;
  for (size_t c = 0; c < run.checkpoints.size(); ++c) {
    const olson2007::Checkpoint& cp = run.checkpoints[c];
    ASSERT_EQ(cp.estimate.size(), static_cast<size_t>(cp.poses));
    if (cp.poses % 20 == 0) {
      Problem2D truth = olson2007::Prefix(full, cp.poses);
      for (int r = 0; r < cp.poses; ++r) truth.poses[r].estimate = world.true_poses[by_rank[r]];
      SolveGroundTruth({}, &truth);
      const double optimum = Chi2(truth);
      EXPECT_NEAR(Chi2At(full, cp.estimate), optimum, 1e-6 * optimum + 1e-12) << cp.poses << " poses";
      EXPECT_GE(cp.max_work[0], 1) << "a solve at " << cp.poses << " poses";
      solves_with_loops += optimum > 1.0;
      continue;
    }
    EXPECT_EQ(cp.max_work[0], 0) << "no solve before " << cp.poses << " poses";
    const std::vector<SE2> solved = c == 0 ? std::vector<SE2>{full.poses[by_rank[0]].estimate}  // the gauge
                                           : run.checkpoints[c - 1].estimate;
    for (size_t r = 0; r < solved.size(); ++r) {
      EXPECT_EQ(cp.estimate[r].x(), solved[r].x()) << "pose " << r;
      EXPECT_EQ(cp.estimate[r].y(), solved[r].y()) << "pose " << r;
      EXPECT_EQ(cp.estimate[r].theta(), solved[r].theta()) << "pose " << r;
    }
    for (size_t r = solved.size(); r < cp.estimate.size(); ++r) {
      const PoseEdge* odometry = nullptr;
      for (const PoseEdge& e : full.edges)
        if (e.from == by_rank[r - 1] && e.to == by_rank[r]) odometry = &e;
      ASSERT_NE(odometry, nullptr);
      const SE2 expected = cp.estimate[r - 1] * odometry->measurement;
      EXPECT_NEAR(cp.estimate[r].x(), expected.x(), 1e-12);
      EXPECT_NEAR(cp.estimate[r].y(), expected.y(), 1e-12);
      EXPECT_NEAR(cp.estimate[r].theta(), expected.theta(), 1e-12);
    }
  }
  EXPECT_GE(solves_with_loops, 5);  // the world closes loops: the check is not on chains only
}

// Run on a generated file: every method's checkpoints, ratio 1 after each solve, above 1 between solves when
// dead reckoning has missed loop closures, and never below the prefix optimum.
TEST(Olson2007Run, ReportsEveryMethodAgainstThePrefixOptimum) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "olson2007_run";
  std::filesystem::create_directories(dir);
  WriteG2oFile(World().problem, (dir / "world.g2o").string());
  olson2007::Options o;
  o.file = (dir / "world.g2o").string();
  o.every = 10;
  o.batch_every = {1, 20};
  o.timing_runs = 0;
  o.out_dir = dir.string();
  const std::string md = olson2007::Run(o);
  EXPECT_NE(md.find("| gn every 20 |"), std::string::npos) << md;
  std::ifstream in(dir / "world.json");
  const nlohmann::json result = nlohmann::json::parse(in);
  ASSERT_EQ(result["methods"].size(), 3u);  // no treemap without timing runs
  EXPECT_EQ(result["methods"][0]["name"], "sgd-incremental");
  EXPECT_EQ(result["prefix_optima"].size(), 20u);
  for (const nlohmann::json& m : result["methods"]) {
    ASSERT_EQ(m["checkpoints"].size(), 20u) << m["name"];
    EXPECT_GE(m["min_ratio"].get<double>(), 1 - 1e-9) << m["name"];
  }
  const nlohmann::json& every1 = result["methods"][1]["checkpoints"];
  const nlohmann::json& every20 = result["methods"][2]["checkpoints"];
  double worst_between = 1;
  for (size_t c = 0; c < every1.size(); ++c) {
    EXPECT_NEAR(every1[c]["ratio"].get<double>(), 1.0, 1e-6) << every1[c]["poses"];
    if (every20[c]["poses"].get<int>() % 20 == 0)
      EXPECT_NEAR(every20[c]["ratio"].get<double>(), 1.0, 1e-6) << every20[c]["poses"];
    else
      worst_between = std::max(worst_between, every20[c]["ratio"].get<double>());
  }
  EXPECT_GT(worst_between, 1.01);
  // Quality beside the ratio: zero excess at each solve, dead reckoning far above a solve every 20 poses.
  for (size_t c = 0; c < every1.size(); ++c) {
    EXPECT_EQ(every1[c]["dof"].get<int>(), 3 * (every1[c]["poses"].get<int>() - 1));
    EXPECT_LT(std::abs(every1[c]["delta_chi2_per_dof"].get<double>()), 1e-9) << every1[c]["poses"];
    EXPECT_LT(every1[c]["rms_to_optimum_m"].get<double>(), 1e-5) << every1[c]["poses"];
  }
  const double dead_reckoning = result["dead_reckoning"]["delta_chi2_per_dof"]["max"].get<double>();
  EXPECT_GT(dead_reckoning, 2 * result["methods"][2]["delta_chi2_per_dof"]["max"].get<double>());
}

TEST(Olson2007BatchEveryK, RejectsBadKAndBadSteps) {
  EXPECT_THROW(olson2007::MakeBatchEveryK(0), std::invalid_argument);
  olson2007::Options o;
  o.batch_every = {5, -1};
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("--batch-every"), std::string::npos) << why;
  const std::unique_ptr<olson2007::OnlineMethod> m = olson2007::MakeBatchEveryK(2);
  Step first;
  first.pose = 7;
  m->Apply(first);
  EXPECT_THROW(m->Apply(first), std::invalid_argument);  // added twice
  Step orphan;
  orphan.pose = 8;
  orphan.links.push_back(PoseEdge{.from = 3, .to = 8, .measurement = SE2(1.0, 0.0, 0.0)});
  EXPECT_THROW(m->Apply(orphan), std::invalid_argument);  // links to an unknown pose
}

}  // namespace
}  // namespace loopbench
