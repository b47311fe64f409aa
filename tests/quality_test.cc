// Map quality against the optimum: the aligned RMS and the excess chi2 per estimated scalar; the complexity
// sweep's quality table (loopbench/experiments/map_quality.h) on a small generated world.

#include "loopbench/model/quality.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "loopbench/ceres/ground_truth.h"
#include "loopbench/experiments/map_quality.h"
#include "loopbench/model/chi2.h"
#include "test_problems.h"
#include "worlds.h"

namespace loopbench {
namespace {

TEST(AlignedRms, IsZeroForARigidlyMovedCopyAndTheRmsOfWhatIsLeft) {
  const std::vector<Vector2> a = {{0, 0}, {2, 0}, {2, 1}, {0, 1}};
  std::vector<Vector2> moved;
  const SE2 motion(3.0, -1.0, 0.7);
  for (const Vector2& p : a) moved.push_back(TransformPoint(motion, p));
  EXPECT_NEAR(AlignedRms(a, moved), 0.0, 1e-12);
  // Opposite corners pushed apart by +-d along x: symmetric, so no rotation or shift helps; RMS = d / sqrt 2.
  std::vector<Vector2> pushed = a;
  const double d = 0.1;
  pushed[0].x() -= d;
  pushed[2].x() += d;
  pushed[1].x() += d;
  pushed[3].x() -= d;
  EXPECT_GT(AlignedRms(a, pushed), 0.0);
  EXPECT_NEAR(AlignedRms(pushed, pushed), 0.0, 1e-12);
  EXPECT_THROW(AlignedRms(a, {}), std::invalid_argument);
}

TEST(CompareToOptimum, CountsTheExcessChi2PerEstimatedScalar) {
  const Problem2D input = testing::SquareLoop(Vector3(0.2, 0.1, 0.05), testing::Anisotropic());
  const Problem2D optimum = testing::CeresSolution(input);
  const MapQuality at_optimum = CompareToOptimum(optimum, optimum);
  EXPECT_EQ(at_optimum.delta_chi2, 0.0);
  EXPECT_EQ(at_optimum.dof, 3 * 3);  // four poses, the first one fixed
  EXPECT_NEAR(at_optimum.rms_to_optimum_m, 0.0, 1e-12);
  EXPECT_TRUE(std::isnan(at_optimum.rms_to_truth_m));

  const MapQuality start = CompareToOptimum(input, optimum, &input);
  EXPECT_DOUBLE_EQ(start.chi2, Chi2(input));
  EXPECT_DOUBLE_EQ(start.delta_chi2, Chi2(input) - Chi2(optimum));
  EXPECT_GT(start.delta_chi2, 0.0);
  EXPECT_DOUBLE_EQ(start.delta_chi2_per_dof, start.delta_chi2 / 9);
  EXPECT_GT(start.rms_to_optimum_m, 0.0);
  EXPECT_EQ(start.rms_to_truth_m, 0.0);
  const nlohmann::json j = ToJson(at_optimum);
  EXPECT_TRUE(j["rms_to_truth_m"].is_null());
  EXPECT_EQ(j["dof"], 9);
}

TEST(CompareToOptimum, RejectsMapsOfDifferentProblems) {
  const Problem2D square = testing::SquareLoop(Vector3::Zero(), Matrix3::Identity());
  Problem2D fewer = square;
  fewer.poses.pop_back();
  EXPECT_THROW(CompareToOptimum(square, fewer), std::invalid_argument);
}

// The first 100 landmarks of the generated building: the optimum's own map has no excess, a perturbed one
// has, in both the landmark-only measure (poses refitted) and the full one.
TEST(ComplexityQualityTable, IsZeroAtTheOptimumAndPositiveForAPerturbedMap) {
  const complexity::WorldSpec spec = complexity::ParseWorldSpec("building:100", 1);
  const Problem2D problem = complexity::BuildProblem(spec, nullptr);
  const Problem2D truth = complexity::BuildTruth(spec, problem);
  Problem2D optimum = problem;
  GroundTruthOptions g;
  g.max_iterations = 500;
  ASSERT_TRUE(SolveGroundTruth(g, &optimum).best().converged);
  std::vector<Vector2> best, bent;
  for (const PointVertex& v : optimum.points) best.push_back(v.estimate);
  for (size_t j = 0; j < best.size(); ++j) bent.push_back(best[j] + Vector2(j % 2 ? 0.05 : -0.05, 0.0));
  const std::vector<experiments::QualityCandidate> candidates = {
      {"optimum", best, &optimum}, {"bent", bent, nullptr}, {"holed", {Vector2(NAN, 0.0)}, nullptr}};
  const nlohmann::json table = experiments::QualityTable(problem, &truth, candidates, {});
  const double chi2_star = table["optimum"]["chi2_star"];
  EXPECT_NEAR(chi2_star, Chi2(optimum), 1e-9 * chi2_star);
  EXPECT_TRUE(table["optimum"]["converged"]);
  ASSERT_EQ(table["rows"].size(), 3u);
  const nlohmann::json& own = table["rows"][0];
  const nlohmann::json& moved = table["rows"][1];
  EXPECT_EQ(own["engine"], "optimum");
  EXPECT_NEAR(own["landmarks_only"]["delta_chi2"].get<double>(), 0.0, 1e-9 * chi2_star);
  EXPECT_NEAR(own["full"]["delta_chi2"].get<double>(), 0.0, 1e-9 * chi2_star);
  EXPECT_EQ(own["landmarks_only"]["dof"], 2 * 100 - 3);
  EXPECT_NEAR(own["landmarks_only"]["rms_to_optimum_m"].get<double>(), 0.0, 1e-6);
  EXPECT_GT(own["landmarks_only"]["rms_to_truth_m"].get<double>(), 0.0);
  EXPECT_GT(moved["landmarks_only"]["delta_chi2"].get<double>(), 1.0);
  EXPECT_GT(moved["landmarks_only"]["rms_to_optimum_m"].get<double>(), 0.04);
  EXPECT_TRUE(moved["full"].is_null());
  EXPECT_EQ(table["rows"][2]["skipped"], "incomplete map");
}

// A subset of the map judged on its own: the held landmarks stay where they are put, the others move with
// the poses, so holding fewer never costs more, and holding part of the optimum's own map costs nothing.
TEST(ProfilePoses, HoldsOnlyTheGivenLandmarksAndFreesTheRest) {
  const complexity::WorldSpec spec = complexity::ParseWorldSpec("building:100", 1);
  const Problem2D problem = complexity::BuildProblem(spec, nullptr);
  Problem2D optimum = problem;
  GroundTruthOptions g;
  g.max_iterations = 500;
  ASSERT_TRUE(SolveGroundTruth(g, &optimum).best().converged);
  const double chi2_star = Chi2(optimum);
  std::vector<Vector2> best, bent;
  for (const PointVertex& v : optimum.points) best.push_back(v.estimate);
  for (size_t j = 0; j < best.size(); ++j) bent.push_back(best[j] + Vector2(j % 2 ? 0.05 : -0.05, 0.0));
  std::vector<int> half;
  for (int j = 0; j < static_cast<int>(best.size()) / 2; ++j) half.push_back(j);

  GroundTruthRun run;
  const Problem2D all = experiments::ProfilePoses(problem, bent, 500, &run);
  const Problem2D some = experiments::ProfilePoses(problem, bent, 500, &run, &half);
  EXPECT_TRUE(run.converged);
  for (int j : half) EXPECT_EQ(some.points[static_cast<size_t>(j)].estimate, bent[static_cast<size_t>(j)]);
  double moved = 0;
  for (size_t j = half.size(); j < bent.size(); ++j) moved += (some.points[j].estimate - bent[j]).norm();
  EXPECT_GT(moved, 0.01);
  EXPECT_LT(Chi2(some), Chi2(all));
  EXPECT_GT(Chi2(some), chi2_star + 1.0);
  // Half of the optimum's own map held, the other half started bent: the rest finds the optimum again.
  std::vector<Vector2> mixed = bent;
  for (int j : half) mixed[static_cast<size_t>(j)] = best[static_cast<size_t>(j)];
  const Problem2D own = experiments::ProfilePoses(problem, mixed, 500, &run, &half);
  EXPECT_NEAR(Chi2(own), chi2_star, 1e-6 * chi2_star);
  const std::vector<int> outside = {static_cast<int>(best.size())};
  EXPECT_THROW(experiments::ProfilePoses(problem, bent, 500, &run, &outside), std::invalid_argument);
}

}  // namespace
}  // namespace loopbench
