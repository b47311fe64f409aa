#include "loopbench/ceres/incremental_start.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "loopbench/ceres/ground_truth.h"
#include "loopbench/geometry/angles.h"
#include "loopbench/model/chi2.h"
#include "loopbench/model/input_error.h"
#include "loopbench/model/problem2d_builder.h"
#include "loopbench/sim/small_world.h"

namespace loopbench {
namespace {

// A long landmark chain: the small world's grid walk with no pose-to-pose loop closures, sparse landmarks
// seen within 2 m and 0.05 rad of heading noise per 1 m step, so that dead reckoning is far off where the
// walk meets its old landmarks again.
SmallWorld LandmarkChainWorld() {
  SmallWorldOptions o;
  o.poses = 3000;
  o.landmarks = 150;
  o.sigma_theta = 0.05;
  o.sensor_range = 2.0;
  o.closure_probability = 0.0;
  o.seed = 1;
  return GenerateSmallWorld(o);
}

// The redundancy: residual scalars minus estimated scalars (the gauge pose excluded). At the optimum chi2
// follows a chi-square law with r degrees of freedom: mean r, standard deviation sqrt(2 r).
double Redundancy(const Problem2D& p) {
  return 3.0 * static_cast<double>(p.edges.size()) + 2.0 * static_cast<double>(p.observations.size()) -
         3.0 * static_cast<double>(p.poses.size() - p.GaugePoses().size()) -
         2.0 * static_cast<double>(p.points.size() - p.fixed_points.size());
}

TEST(GroundTruth, IncrementalStartReachesTheOptimumWhereEveryBatchStartStalls) {
  const SmallWorld world = LandmarkChainWorld();
  ASSERT_EQ(world.problem.edges.size(), world.problem.poses.size() - 1) << "odometry only";
  const double r = Redundancy(world.problem);
  const double sigma = std::sqrt(2.0 * r);

  // The reference minimum: Ceres from the truth, a plausible optimum by the chi-square law.
  Problem2D from_truth = world.problem;
  for (std::size_t k = 0; k < from_truth.poses.size(); ++k)
    from_truth.poses[k].estimate = world.true_poses[k];
  for (std::size_t k = 0; k < from_truth.points.size(); ++k)
    from_truth.points[k].estimate = world.true_points[k];
  const double optimum = SolveGroundTruth(GroundTruthOptions(), &from_truth).best().final_chi2;
  EXPECT_LT(std::abs(optimum - r), 3.0 * sigma);

  GroundTruthOptions best;
  best.initialisations = GroundTruthOptions::Best();
  Problem2D problem = world.problem;
  const GroundTruthSummary s = SolveGroundTruth(best, &problem);
  ASSERT_EQ(s.runs.size(), 5u);
  // Each batch start converges to a local minimum more than 10 standard deviations above the optimum ...
  for (int k = 0; k < 4; ++k) {
    const GroundTruthRun& run = s.runs[k];
    EXPECT_TRUE(run.converged) << ToString(run.initialisation) << ": " << run.termination;
    EXPECT_GT(run.final_chi2, optimum + 10.0 * sigma) << s.BriefReport();
  }
  // ... and the incremental start reaches the optimum, so `best` picks it.
  ASSERT_EQ(s.best().initialisation, Initialisation::kIncremental) << s.BriefReport();
  EXPECT_TRUE(s.best().converged) << s.best().termination;
  EXPECT_NEAR(s.best().final_chi2, optimum, 1e-6 * optimum) << s.BriefReport();
  EXPECT_TRUE(s.distinct_minima);
  EXPECT_DOUBLE_EQ(Chi2(problem), s.best().final_chi2);
  EXPECT_FALSE(s.best().start.prefix_poses.empty());
}

// A chain of n poses 1 m apart along x, the lowest id first, with a landmark beside every pose seen from it
// and from the next.
Problem2D Chain(int n, double heading_error) {
  Problem2DBuilder builder("chain");
  for (int k = 0; k < n; ++k) builder.AddPose(k, SE2(k + 0.3 * std::sin(k), 0.2 * k, heading_error * k), 0);
  for (int k = 0; k < n; ++k) builder.AddPoint(1000 + k, Vector2(k + 0.5, 1.0), 0);
  for (int k = 0; k + 1 < n; ++k)
    builder.AddEdge(k, k + 1, SE2(1.0, 0.0, 0.0), 100.0 * Matrix3::Identity(), 0);
  for (int k = 0; k < n; ++k) {
    builder.AddObservation(k, 1000 + k, Vector2(0.5, 1.0), 100.0 * Matrix2::Identity(), 0);
    if (k + 1 < n)
      builder.AddObservation(k + 1, 1000 + k, Vector2(-0.5, 1.0), 100.0 * Matrix2::Identity(), 0);
  }
  return std::move(builder).Build();
}

TEST(IncrementalStart, SolvesThePrefixesOfTheDocumentedSchedule) {
  Problem2D problem = Chain(100, 0.01);
  IncrementalStartOptions options;
  options.first_solve_poses = 10;
  options.growth = 2.0;
  const IncrementalStartSummary s = InitialiseIncremental(options, &problem);
  EXPECT_EQ(s.prefix_poses, (std::vector<int>{10, 20, 40, 80}));
  options.first_solve_poses = 2;
  options.growth = 1.2;  // ceil(1.2 * 2) = 3, then 4, 5, 6, 8: never less than one pose more
  problem = Chain(9, 0.01);
  EXPECT_EQ(InitialiseIncremental(options, &problem).prefix_poses, (std::vector<int>{2, 3, 4, 5, 6, 8}));
  // Noise-free: every prefix is solved exactly, and the start is the optimum.
  EXPECT_LT(Chi2(problem), 1e-12);
}

TEST(IncrementalStart, HoldsTheGaugeWhereverItIs) {
  Problem2D problem = Chain(30, 0.02);
  problem.fixed_poses = {problem.FindPose(17)};
  problem.fixed_points = {problem.FindPoint(1025)};
  const SE2 pose = problem.poses[problem.FindPose(17)].estimate;
  const Vector2 point = problem.points[problem.FindPoint(1025)].estimate;
  IncrementalStartOptions options;
  options.first_solve_poses = 4;
  const IncrementalStartSummary s = InitialiseIncremental(options, &problem);
  EXPECT_FALSE(s.prefix_poses.empty());
  EXPECT_EQ(problem.poses[problem.FindPose(17)].estimate.translation(), pose.translation());
  EXPECT_EQ(problem.poses[problem.FindPose(17)].estimate.theta(), pose.theta());
  EXPECT_EQ(problem.points[problem.FindPoint(1025)].estimate, point);
  EXPECT_TRUE(std::isfinite(Chi2(problem)));
  // Ceres from it reaches the chordal start's minimum.
  GroundTruthOptions both;
  both.initialisations = {Initialisation::kChordal, Initialisation::kIncremental};
  const GroundTruthSummary summary = SolveGroundTruth(both, &problem);
  EXPECT_FALSE(summary.distinct_minima) << summary.BriefReport();
}

TEST(IncrementalStart, WorksOnAPoseGraphWithLoopClosures) {
  SmallWorldOptions o;
  o.poses = 300;
  Problem2D problem = GenerateSmallWorld(o).problem;
  GroundTruthOptions three;
  three.initialisations = {Initialisation::kOdometry, Initialisation::kChordal, Initialisation::kIncremental};
  const GroundTruthSummary summary = SolveGroundTruth(three, &problem);
  EXPECT_FALSE(summary.distinct_minima) << summary.BriefReport();
  // Its start is dead reckoning corrected by the prefix solves.
  EXPECT_LT(summary.runs[2].initial_chi2, summary.runs[0].initial_chi2) << summary.BriefReport();
}

TEST(IncrementalStart, RejectsBadOptions) {
  const std::vector<std::pair<std::string, void (*)(IncrementalStartOptions*)>> cases = {
      {"first_solve_poses", [](IncrementalStartOptions* o) { o->first_solve_poses = 1; }},
      {"growth", [](IncrementalStartOptions* o) { o->growth = 1.0; }},
      {"growth", [](IncrementalStartOptions* o) { o->growth = std::nan(""); }},
      {"max_iterations", [](IncrementalStartOptions* o) { o->max_iterations = 0; }},
      {"function_tolerance", [](IncrementalStartOptions* o) { o->function_tolerance = -1.0; }},
  };
  for (const auto& [what, breaker] : cases) {
    IncrementalStartOptions options;
    breaker(&options);
    std::string error;
    EXPECT_FALSE(options.IsValid(&error));
    EXPECT_NE(error.find(what), std::string::npos) << error;
    Problem2D problem = Chain(5, 0.0);
    EXPECT_THROW(InitialiseIncremental(options, &problem), std::invalid_argument) << what;
    GroundTruthOptions ground_truth;
    ground_truth.incremental = options;
    EXPECT_FALSE(ground_truth.IsValid(nullptr)) << what;
  }
}

TEST(IncrementalStart, TheModelsInitialiseSaysItNeedsASolver) {
  Initialisation init = Initialisation::kFile;
  ASSERT_TRUE(ParseInitialisation("incremental", &init));
  EXPECT_EQ(init, Initialisation::kIncremental);
  EXPECT_EQ(ToString(init), "incremental");
  Problem2D problem = Chain(5, 0.0);
  try {
    Initialise(init, &problem);
    ADD_FAILURE() << "Initialise accepted the incremental start";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("InitialiseStart"), std::string::npos) << e.what();
  }
  InitialiseStart(init, IncrementalStartOptions(), &problem);  // the same call through the solver layer
  EXPECT_LT(Chi2(problem), 1e-20);
}

// Odometry whose composition overflows: chi2 of the first prefix is not finite, which is bad input at the
// record that overflows, named with the file.
TEST(IncrementalStart, OverflowingInputIsBadInputAtItsRecord) {
  Problem2DBuilder builder("huge.g2o");
  builder.AddPose(0, SE2(0.0, 0.0, 0.0), 1);
  builder.AddPose(1, SE2(0.0, 0.0, 0.0), 2);
  builder.AddPose(2, SE2(0.0, 0.0, 0.0), 3);
  builder.AddPoint(10, Vector2(0.0, 0.0), 4);
  builder.AddEdge(0, 1, SE2(1e200, 0.0, 0.0), Matrix3::Identity(), 5);
  builder.AddEdge(1, 2, SE2(1.0, 0.0, 0.0), Matrix3::Identity(), 6);
  builder.AddObservation(0, 10, Vector2(1.0, 0.0), Matrix2::Identity(), 7);
  builder.AddObservation(1, 10, Vector2(1.0, 0.0), Matrix2::Identity(), 8);
  Problem2D problem = std::move(builder).Build();
  IncrementalStartOptions options;
  options.first_solve_poses = 2;
  try {
    InitialiseIncremental(options, &problem);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("huge.g2o:8: ", 0), 0u) << e.what();
    EXPECT_NE(std::string(e.what()).find("not finite"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace loopbench
