// The gn engine (gn/gauss_newton.h, gn/jacobians.h) and the auto engine (gn/auto.h): analytic Jacobians
// against numeric ones, the same chi2 as Ceres from the same start (generated worlds; the public M3500 and
// Intel files when ../shared/data has them), the gauge, the damping fallback, and bad input.

#include <gtest/gtest.h>

#include <filesystem>
#include <random>
#include <stdexcept>
#include <string>

#include "loopbench/ceres/ground_truth.h"
#include "loopbench/engine/registry.h"
#include "loopbench/gn/auto.h"
#include "loopbench/gn/gauss_newton.h"
#include "loopbench/gn/jacobians.h"
#include "loopbench/io/g2o.h"
#include "loopbench/model/chi2.h"
#include "loopbench/model/input_error.h"
#include "loopbench/model/residuals.h"
#include "loopbench/sim/manhattan.h"
#include "loopbench/sim/small_world.h"
#include "numeric_diff.h"
#include "test_problems.h"

namespace loopbench {
namespace {

using testing::NumericJacobian;

// Ceres from the problem's own estimate, to convergence (1000 iterations at most).
double CeresChi2(Problem2D problem) {
  GroundTruthOptions options;
  options.max_iterations = 1000;
  return SolveGroundTruth(options, &problem).best().final_chi2;
}

void ExpectSameChi2(double gn, double ceres, const std::string& what) {
  EXPECT_NEAR(gn, ceres, 1e-9 * ceres) << what << ": gn " << gn << ", ceres " << ceres;
}

TEST(GnJacobians, MatchNumericDerivatives) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int trial = 0; trial < 50; ++trial) {
    const SE2 xi(u(rng), u(rng), u(rng)), xj(u(rng), u(rng), u(rng)), z(u(rng), u(rng), u(rng));
    Matrix3 J_e_xi, J_e_xj;
    const Vector3 e = gn::LinearizePoseEdge(xi, xj, z, &J_e_xi, &J_e_xj);
    // The same error as the model's (the wrap can differ only at +-pi).
    const Vector3 model = PoseEdgeError(xi, xj, z);
    EXPECT_LT((e - model).head<2>().norm(), 1e-12);
    EXPECT_NEAR(NormalizeAngle(e.z() - model.z()), 0.0, 1e-12);
    auto wrapped = [](Vector3 v) { return Vector3(v.x(), v.y(), NormalizeAngle(v.z())); };
    const auto f_i = [&](const Vector3& x) -> Vector3 {
      Matrix3 a, b;
      return wrapped(gn::LinearizePoseEdge(SE2::FromVector(x), xj, z, &a, &b) - e) + e;
    };
    const auto f_j = [&](const Vector3& x) -> Vector3 {
      Matrix3 a, b;
      return wrapped(gn::LinearizePoseEdge(xi, SE2::FromVector(x), z, &a, &b) - e) + e;
    };
    const Vector3 vi(xi.x(), xi.y(), xi.theta()), vj(xj.x(), xj.y(), xj.theta());
    EXPECT_LT((J_e_xi - NumericJacobian<3, 3>(f_i, vi)).norm(), 1e-6) << "trial " << trial;
    EXPECT_LT((J_e_xj - NumericJacobian<3, 3>(f_j, vj)).norm(), 1e-6) << "trial " << trial;

    const Vector2 l(u(rng), u(rng)), zl(u(rng), u(rng));
    Matrix23 J_o_x;
    Matrix2 J_o_l;
    const Vector2 o = gn::LinearizeObservation(xi, l, zl, &J_o_x, &J_o_l);
    EXPECT_LT((o - ObservationError(xi, l, zl)).norm(), 1e-12);
    const auto g_x = [&](const Vector3& x) -> Vector2 {
      Matrix23 a;
      Matrix2 b;
      return gn::LinearizeObservation(SE2::FromVector(x), l, zl, &a, &b);
    };
    const auto g_l = [&](const Vector2& p) -> Vector2 {
      Matrix23 a;
      Matrix2 b;
      return gn::LinearizeObservation(xi, p, zl, &a, &b);
    };
    EXPECT_LT((J_o_x - NumericJacobian<2, 3>(g_x, vi)).norm(), 1e-6);
    EXPECT_LT((J_o_l - NumericJacobian<2, 2>(g_l, l)).norm(), 1e-6);
  }
}

TEST(GaussNewton, MatchesCeresOnGeneratedManhattanWorlds) {
  for (std::uint64_t seed : {1, 2, 3}) {
    ManhattanOptions options;
    options.poses = 600;
    options.seed = seed;
    Problem2D problem = GenerateManhattan(options).problem;
    const double ceres = CeresChi2(problem);
    const GaussNewtonSummary s = SolveGaussNewton(GaussNewtonOptions{}, &problem);
    EXPECT_TRUE(s.converged) << s.BriefReport();
    EXPECT_EQ(s.final_chi2, Chi2(problem));
    ExpectSameChi2(s.final_chi2, ceres, "manhattan seed " + std::to_string(seed));
  }
}

TEST(GaussNewton, MatchesCeresOnALandmarkWorldAndWithSupernodalFactors) {
  SmallWorldOptions options;
  options.poses = 150;
  options.landmarks = 40;
  const Problem2D world = GenerateSmallWorld(options).problem;
  ASSERT_FALSE(world.observations.empty());
  const double ceres = CeresChi2(world);
  for (bool supernodal : {false, true}) {
    Problem2D problem = world;
    GaussNewtonOptions o;
    o.supernodal = supernodal;
    const GaussNewtonSummary s = SolveGaussNewton(o, &problem);
    EXPECT_TRUE(s.converged) << s.BriefReport();
    ExpectSameChi2(s.final_chi2, ceres, supernodal ? "supernodal" : "simplicial");
  }
}

TEST(GaussNewton, HoldsTheGaugeFixed) {
  Problem2D problem = testing::SquareLoop(Vector3(0.3, -0.2, 0.4), testing::Anisotropic());
  problem.fixed_poses = {1, 3};
  const Problem2D start = problem;
  const double ceres = CeresChi2(problem);
  const GaussNewtonSummary s = SolveGaussNewton(GaussNewtonOptions{}, &problem);
  ExpectSameChi2(s.final_chi2, ceres, "square with two fixed poses");
  for (int p : {1, 3}) {
    EXPECT_EQ(problem.poses[p].estimate.x(), start.poses[p].estimate.x());
    EXPECT_EQ(problem.poses[p].estimate.theta(), start.poses[p].estimate.theta());
  }
  EXPECT_NE(problem.poses[0].estimate.x(), start.poses[0].estimate.x());
}

// A Manhattan world with 0.3 rad of extra rotation noise, from dead reckoning: Gauss-Newton steps overshoot
// and raise chi2, so the damped fallback must take over; it ends at a minimum (Ceres from there stays).
TEST(GaussNewton, FallsBackToDampingWhenAStepRaisesChi2) {
  ManhattanOptions options;
  options.poses = 300;
  options.extra_rotation_sigma = 0.3;
  Problem2D problem = GenerateManhattan(options).problem;
  const GaussNewtonSummary s = SolveGaussNewton(GaussNewtonOptions{}, &problem);
  EXPECT_GT(s.rejected_steps, 0) << s.BriefReport();
  EXPECT_TRUE(s.converged) << s.BriefReport();
  EXPECT_LT(s.final_chi2, s.initial_chi2);
  ExpectSameChi2(s.final_chi2, CeresChi2(problem), "ceres from gn's result");
}

TEST(GaussNewton, RejectsBadOptionsAndMalformedProblems) {
  Problem2D problem = testing::SquareLoop(Vector3(0.1, 0, 0), Matrix3::Identity());
  GaussNewtonOptions bad;
  bad.max_iterations = -1;
  EXPECT_THROW(SolveGaussNewton(bad, &problem), std::invalid_argument);
  bad = {};
  bad.function_tolerance = -1;
  EXPECT_THROW(SolveGaussNewton(bad, &problem), std::invalid_argument);
  bad = {};
  bad.initial_lambda = 0;
  EXPECT_THROW(SolveGaussNewton(bad, &problem), std::invalid_argument);
  Problem2D broken = problem;
  broken.edges[0].to = 17;  // no such pose
  EXPECT_THROW(SolveGaussNewton(GaussNewtonOptions{}, &broken), std::invalid_argument);
  Problem2D nan = problem;
  nan.poses[2].estimate = SE2(std::nan(""), 0, 0);
  EXPECT_THROW(SolveGaussNewton(GaussNewtonOptions{}, &nan), InputError);  // bad input, not a refusal
  // Through the registry, the same checks.
  EngineOptions engine;
  engine.gn.step_tolerance = -2;
  EXPECT_THROW(RunEngine("gn", engine, &problem), std::invalid_argument);
  engine = {};
  engine.auto_sgd_gn.sgd.stopping.max_iterations = -1;
  EXPECT_THROW(RunEngine("auto", engine, &problem), std::invalid_argument);
  engine = {};
  engine.auto_sgd_gn.sgd.stopping.max_seconds = 1;
  EXPECT_THROW(RunEngine("auto", engine, &problem), std::invalid_argument);
}

TEST(GaussNewton, ReportsNothingToDoWhenEveryVertexIsFixed) {
  Problem2D problem = testing::SquareLoop(Vector3(0.1, 0, 0), Matrix3::Identity());
  problem.fixed_poses = {0, 1, 2, 3};
  const GaussNewtonSummary s = SolveGaussNewton(GaussNewtonOptions{}, &problem);
  EXPECT_EQ(s.stop_reason, "no_variables");
  EXPECT_EQ(s.final_chi2, s.initial_chi2);
}

// The public files, from their own estimates (skipped without ../shared/data).
TEST(GaussNewton, MatchesCeresOnThePublicM3500) {
  const std::string path = std::string(LOOPBENCH_SHARED_DATA_DIR) + "/input_M3500_g2o.g2o";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is absent";
  Problem2D problem = ReadG2oFile(path);
  const double ceres = CeresChi2(problem);
  const GaussNewtonSummary s = SolveGaussNewton(GaussNewtonOptions{}, &problem);
  EXPECT_TRUE(s.converged) << s.BriefReport();
  ExpectSameChi2(s.final_chi2, ceres, "M3500");
  EXPECT_NEAR(s.final_chi2, 137.913, 5e-4);
}

// Intel from its dead reckoning is the poor-start case: auto reaches the stated optimum, and gn from there
// agrees with Ceres from there.
TEST(Auto, ReachesTheOptimumOfThePublicIntel) {
  const std::string path = std::string(LOOPBENCH_SHARED_DATA_DIR) + "/input_INTEL_g2o.g2o";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is absent";
  Problem2D problem = ReadG2oFile(path);
  const AutoSummary s = SolveAuto(AutoOptions{}, &problem);
  EXPECT_TRUE(s.converged);
  EXPECT_NEAR(s.final_chi2, 215.830, 5e-4);
  ExpectSameChi2(s.final_chi2, CeresChi2(problem), "Intel after auto");
}

// A poor-initial Manhattan world (extra rotation noise 0.2 rad, as M3500b): auto from dead reckoning ends at
// least as low as Ceres from its best of four starts.
TEST(Auto, ReachesAtLeastCeresBestOnAPoorInitialWorld) {
  ManhattanOptions options;
  options.poses = 1000;
  options.seed = 3;
  options.extra_rotation_sigma = 0.2;
  Problem2D problem = GenerateManhattan(options).problem;
  Problem2D best = problem;
  GroundTruthOptions ceres;
  ceres.initialisations = GroundTruthOptions::Best();
  const double ceres_best = SolveGroundTruth(ceres, &best).best().final_chi2;
  const EngineSummary s = RunEngine("auto", EngineOptions{}, &problem);
  EXPECT_TRUE(s.converged);
  EXPECT_LE(s.final_chi2, ceres_best * (1 + 1e-9)) << "ceres --init best: " << ceres_best;
}

// A world poor enough (extra rotation noise 0.4 rad) that SGD then gn ends in a local minimum far above
// what the chi-square law allows: the goodness-of-fit check retries from the chordal start, keeps that
// minimum, and ends at least as low as Ceres from its best of four starts.
TEST(Auto, RetriesFromTheChordalStartWhenTheMinimumFailsTheFitTest) {
  ManhattanOptions options;
  options.poses = 1000;
  options.seed = 2;
  options.extra_rotation_sigma = 0.4;
  const Problem2D world = GenerateManhattan(options).problem;
  AutoOptions no_retry;
  no_retry.fit_sigmas = 0.0;
  Problem2D stalled = world;
  const AutoSummary first = SolveAuto(no_retry, &stalled);
  EXPECT_FALSE(first.retried);

  Problem2D problem = world;
  const AutoSummary s = SolveAuto(AutoOptions{}, &problem);
  EXPECT_GT(first.final_chi2, s.fit_threshold) << "the world no longer exercises the retry";
  EXPECT_EQ(s.redundancy, 3 * static_cast<int>(world.edges.size() - world.poses.size() + 1));
  EXPECT_TRUE(s.retried);
  EXPECT_TRUE(s.retry_kept);
  EXPECT_TRUE(s.converged);
  EXPECT_LT(s.final_chi2, s.fit_threshold);
  EXPECT_DOUBLE_EQ(s.final_chi2, Chi2(problem)) << "the kept minimum is the problem's estimate";
  Problem2D best = world;
  GroundTruthOptions ceres;
  ceres.initialisations = GroundTruthOptions::Best();
  const double ceres_best = SolveGroundTruth(ceres, &best).best().final_chi2;
  EXPECT_LE(s.final_chi2, ceres_best * (1 + 1e-9)) << "ceres --init best: " << ceres_best;
}

TEST(Auto, RejectsANegativeFitThreshold) {
  AutoOptions options;
  options.fit_sigmas = -1.0;
  std::string why;
  EXPECT_FALSE(options.IsValid(&why));
  EXPECT_NE(why.find("fit_sigmas"), std::string::npos);
  Problem2D problem = testing::SquareLoop(Vector3(0.3, -0.2, 0.4), testing::Anisotropic());
  EXPECT_THROW(SolveAuto(options, &problem), std::invalid_argument);
}

TEST(Auto, SkipsSgdWhenTheGaugeIsNotOnePose) {
  Problem2D problem = testing::SquareLoop(Vector3(0.3, -0.2, 0.4), testing::Anisotropic());
  problem.fixed_poses = {0, 2};
  const double ceres = CeresChi2(problem);
  const AutoSummary s = SolveAuto(AutoOptions{}, &problem);
  EXPECT_FALSE(s.sgd_skipped.empty());
  ExpectSameChi2(s.final_chi2, ceres, "square with two fixed poses");
}

}  // namespace
}  // namespace loopbench
