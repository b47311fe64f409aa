// The engine registry: every engine through one interface, checked against Ceres' optimum of the same data.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "loopbench/engine/registry.h"
#include "loopbench/model/chi2.h"
#include "loopbench/sim/small_world.h"
#include "test_problems.h"

namespace loopbench {
namespace {

// A landmark world driven once, without loop closures: the EKF's case.
Problem2D OdometryLandmarkWorld() {
  SmallWorldOptions o;
  o.poses = 80;
  o.landmarks = 30;
  o.closure_probability = 0.0;
  o.seed = 3;
  return GenerateSmallWorld(o).problem;
}

double CeresChi2(Problem2D problem) { return RunEngine("ceres", EngineOptions{}, &problem).final_chi2; }

TEST(EngineRegistry, ListsEveryEngineOnceWithItsOptions) {
  std::vector<std::string> names;
  for (const EngineInfo& e : Engines()) names.push_back(e.name);
  EXPECT_EQ(names, (std::vector<std::string>{"ceres", "sgd", "gauss-seidel", "mlr", "treemap", "ekf", "cekf",
                                             "gn", "auto", "sgd-incremental"}));
  ASSERT_NE(FindEngine("treemap"), nullptr);
  const std::vector<std::string>& t = FindEngine("treemap")->options;
  EXPECT_NE(std::find(t.begin(), t.end(), "--window"), t.end());
  EXPECT_EQ(std::find(t.begin(), t.end(), "--order"), t.end());
  EXPECT_EQ(FindEngine("levenberg"), nullptr);
}

// Every pose-graph engine, run long enough, ends at Ceres' optimum of the corrupted square (SGD, whose
// learning rate decays, within a few per cent, online SGD within 10 %: both are followed by a polish for the
// exact optimum), and
// reports the chi2 of the estimate it left in the problem.
TEST(EngineRegistry, EveryPoseGraphEngineReachesCeresOptimum) {
  const Problem2D input = testing::SquareLoop(Vector3(0.1, -0.05, 0.05), testing::Anisotropic());
  const double chi2_star = CeresChi2(input);
  EngineOptions options;
  StoppingRule stopping;
  stopping.max_iterations = 3000;
  options.SetStopping(stopping);
  options.treemap.final_relinearizations = 5;
  options.sgd_incremental.final_passes = 20;
  for (const EngineInfo& e : Engines()) {
    if (!e.pose_graphs) continue;
    Problem2D p = input;
    const EngineSummary s = RunEngine(e.name, options, &p);
    EXPECT_EQ(s.engine, e.name);
    EXPECT_DOUBLE_EQ(s.final_chi2, Chi2(p)) << e.name;
    const double tolerance = e.name == "sgd" ? 5e-2 : e.name == "sgd-incremental" ? 1e-1 : 1e-4;
    EXPECT_NEAR(s.final_chi2, chi2_star, tolerance * chi2_star) << e.name;
    EXPECT_GT(s.initial_chi2, s.final_chi2) << e.name;
    const nlohmann::json j = ToJson(s);
    for (const char* key : {"engine", "initial_chi2", "final_chi2", "iterations", "seconds", "converged",
                            "stop_reason", "summary", "options"})
      EXPECT_TRUE(j.contains(key)) << e.name << " " << key;
  }
}

// The EKF's landmarks are its estimate given every measurement, the optimum of the batch problem up to
// linearisation errors: much closer to Ceres' optimum than the first sightings (dead reckoning) are.
TEST(EngineRegistry, EkfEndsNearCeresOptimumOnAnOdometryLandmarkWorld) {
  const Problem2D input = OdometryLandmarkWorld();
  Problem2D optimum = input;
  RunEngine("ceres", EngineOptions{}, &optimum);
  Problem2D ekf = input;
  const EngineSummary s = RunEngine("ekf", EngineOptions{}, &ekf);
  EXPECT_EQ(s.iterations, static_cast<int>(input.poses.size()));
  EXPECT_DOUBLE_EQ(s.final_chi2, Chi2(ekf));
  EXPECT_LT(s.final_chi2, s.initial_chi2);
  EXPECT_GE(s.final_chi2, Chi2(optimum) * (1 - 1e-9));  // filtered poses: never below the optimum
  double worst = 0, worst_start = 0;
  for (size_t j = 0; j < input.points.size(); ++j) {
    worst = std::max(worst, (ekf.points[j].estimate - optimum.points[j].estimate).norm());
    worst_start = std::max(worst_start, (input.points[j].estimate - optimum.points[j].estimate).norm());
  }
  EXPECT_LT(worst, 0.25 * worst_start) << worst << " m against " << worst_start << " m at the start";
  const SE2 last = ekf.poses.back().estimate, best = optimum.poses.back().estimate;
  const SE2 start = input.poses.back().estimate;
  EXPECT_LT((last.translation() - best.translation()).norm(),
            0.25 * (start.translation() - best.translation()).norm());
}

TEST(EngineRegistry, RejectsProblemsAnEngineDoesNotTake) {
  const Problem2D square = testing::SquareLoop(Vector3(0.1, 0, 0), Matrix3::Identity());
  Problem2D p = square;
  EXPECT_THROW(RunEngine("ekf", EngineOptions{}, &p), std::invalid_argument);  // no landmarks, a loop
  Problem2D landmarks = OdometryLandmarkWorld();
  EXPECT_THROW(RunEngine("gauss-seidel", EngineOptions{}, &landmarks), std::invalid_argument);
  EXPECT_THROW(RunEngine("levenberg", EngineOptions{}, &p), std::invalid_argument);
}

}  // namespace
}  // namespace loopbench
