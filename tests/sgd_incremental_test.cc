// Online SGD (sgd/incremental.h): a loop it solves exactly, the bound on each step's work, and bad input
// rejected as the other engines reject it.

#include <gtest/gtest.h>

#include <cmath>

#include "loopbench/engine/registry.h"
#include "loopbench/model/chi2.h"
#include "loopbench/model/input_error.h"
#include "loopbench/sgd/incremental.h"
#include "loopbench/sim/manhattan.h"
#include "loopbench/sim/small_world.h"
#include "test_problems.h"

namespace loopbench {
namespace {

// The stiff square (test_problems.h) is linear in the positions: the closure's step sized by the loop's
// information (3 sides of information w against a closure of w) moves the last pose 3/4 of delta, a quarter
// per side, which is the optimum chi2* = w |delta|^2 / 4. The refresh updates do not keep it exactly there
// (their fixed point is near the optimum, not at it, docs/sgd.md §5.4); the default single-pose relaxations
// and 5 passes at the end keep chi2 within 2 % of chi2*.
TEST(SgdIncremental, ReachesTheOptimumOfAHandSolvableLoop) {
  const testing::StiffSquareLoop loop;
  const double chi2_star = loop.w * loop.delta.squaredNorm() / 4;
  Problem2D p = loop.Make();
  SgdIncrementalOptions o;
  o.updates_per_step = 0;
  o.relaxations_per_step = 0;
  const SgdIncrementalSummary exact = SolveSgdIncremental(o, &p);
  EXPECT_NEAR(exact.incremental_chi2, chi2_star, 1e-9 * chi2_star);
  EXPECT_GT(exact.initial_chi2, 3 * chi2_star);
  p = loop.Make();
  o = {};
  o.final_passes = 5;
  const SgdIncrementalSummary s = SolveSgdIncremental(o, &p);
  EXPECT_NEAR(s.final_chi2, chi2_star, 2e-2 * chi2_star);
  EXPECT_DOUBLE_EQ(s.final_chi2, Chi2(p));
}

// The corrupted anisotropic square: Ceres' optimum within 10 % after 20 passes (the fixed point is near, not
// at, the optimum: 9 % above it here; batch SGD ends within 5 %).
TEST(SgdIncremental, EndsNearCeresOptimumOfACorruptedSquare) {
  const Problem2D input = testing::SquareLoop(Vector3(0.1, -0.05, 0.05), testing::Anisotropic());
  Problem2D optimum = input;
  const double chi2_star = RunEngine("ceres", EngineOptions{}, &optimum).final_chi2;
  EngineOptions options;
  options.sgd_incremental.final_passes = 20;
  Problem2D p = input;
  const EngineSummary s = RunEngine("sgd-incremental", options, &p);
  EXPECT_NEAR(s.final_chi2, chi2_star, 1e-1 * chi2_star);
  EXPECT_LT(s.final_chi2, s.initial_chi2);
}

// On a generated 600-pose Manhattan world fed in pose order, the single-pose relaxations (docs/sgd.md §5.3)
// keep chi2 within 1.1x of the optimum of the whole graph at the last step; the refresh updates alone (20 a
// step, the former default) end far above it.
TEST(SgdIncremental, RelaxationsTrackTheOptimumOfTheDataSoFar) {
  ManhattanOptions mo;
  mo.poses = 600;
  const Problem2D problem = GenerateManhattan(mo).problem;
  Problem2D optimum = problem;
  const double chi2_star = RunEngine("gn", EngineOptions{}, &optimum).final_chi2;
  Problem2D relaxed = problem;
  const SgdIncrementalSummary s = SolveSgdIncremental({}, &relaxed);
  EXPECT_LT(s.incremental_chi2, 1.1 * chi2_star);
  EXPECT_GE(s.incremental_chi2, chi2_star * (1 - 1e-9));
  EXPECT_EQ(s.relaxations, 599LL * SgdIncrementalOptions{}.relaxations_per_step);
  SgdIncrementalOptions refresh_only;
  refresh_only.relaxations_per_step = 0;
  refresh_only.updates_per_step = 20;
  Problem2D refreshed = problem;
  const double refreshed_chi2 = SolveSgdIncremental(refresh_only, &refreshed).incremental_chi2;
  EXPECT_GT(refreshed_chi2, 2 * chi2_star);
}

// Every step does its own links plus at most updates_per_step refresh updates and relaxations_per_step
// single-pose relaxations, whatever the graph.
TEST(SgdIncremental, BoundsTheUpdatesOfEveryStep) {
  ManhattanOptions mo;
  mo.poses = 600;
  const Problem2D problem = GenerateManhattan(mo).problem;
  SgdIncrementalOptions o;
  o.updates_per_step = 7;
  o.relaxations_per_step = 11;
  SgdIncremental sgd(o);
  ProblemStepSource steps(problem);
  long long updates = 0;
  int busy_steps = 0;
  for (Step step; steps.Next(&step);) {
    sgd.Apply(step);
    const int loops = step.links.empty() ? 0 : static_cast<int>(step.links.size()) - 1;
    ASSERT_LE(sgd.last_step_updates(), loops + o.updates_per_step) << "pose " << step.pose;
    ASSERT_LE(sgd.last_step_increments(),
              (loops + o.updates_per_step + 1) * static_cast<long long>(sgd.size()));
    ASSERT_EQ(sgd.last_step_relaxations(), sgd.size() > 1 ? o.relaxations_per_step : 0)
        << "pose " << step.pose;
    busy_steps += sgd.last_step_updates() == loops + o.updates_per_step;
    updates += sgd.last_step_updates();
  }
  EXPECT_EQ(updates, sgd.updates());
  EXPECT_GT(busy_steps, 100);  // the refresh does run, up to its budget
  EXPECT_EQ(sgd.size(), 600);
}

TEST(SgdIncremental, RejectsBadInputAsTheOtherEnginesDo) {
  Problem2D empty;
  empty.source = "empty.g2o";
  EXPECT_THROW(RunEngine("treemap", EngineOptions{}, &empty), std::invalid_argument);
  EXPECT_THROW(RunEngine("sgd-incremental", EngineOptions{}, &empty), std::invalid_argument);
  SmallWorldOptions so;
  so.poses = 20;
  so.landmarks = 5;
  Problem2D landmarks = GenerateSmallWorld(so).problem;
  EXPECT_THROW(RunEngine("gauss-seidel", EngineOptions{}, &landmarks), std::invalid_argument);
  EXPECT_THROW(RunEngine("sgd-incremental", EngineOptions{}, &landmarks), std::invalid_argument);
  for (const char* engine : {"sgd", "sgd-incremental"}) {
    Problem2D far = testing::SquareLoop(Vector3(0.1, 0, 0), Matrix3::Identity());
    far.source = "far.g2o";
    far.poses[0].estimate = SE2(1e155, 0, 0);  // chi2 overflows
    try {
      RunEngine(engine, EngineOptions{}, &far);
      ADD_FAILURE() << engine << " returned a report";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), "far.g2o") << engine;
    }
  }
  SgdIncrementalOptions bad;
  bad.updates_per_step = -1;
  EXPECT_THROW(SgdIncremental{bad}, std::invalid_argument);
  bad = {};
  bad.relaxations_per_step = -1;
  EXPECT_THROW(SgdIncremental{bad}, std::invalid_argument);
  EngineOptions options;
  options.sgd_incremental.relaxation = std::nan("");
  Problem2D square = testing::SquareLoop(Vector3(0.1, 0, 0), Matrix3::Identity());
  EXPECT_THROW(RunEngine("sgd-incremental", options, &square), std::invalid_argument);
  SgdIncremental sgd({});
  Step first;
  first.pose = 0;
  sgd.Apply(first);
  Step observing;
  observing.pose = 1;
  observing.links.push_back({0, 1, SE2(1, 0, 0), Matrix3::Identity(), 0});
  observing.observations.push_back({1, 0, Vector2(1, 0), Matrix2::Identity(), 0});
  EXPECT_THROW(sgd.Apply(observing), std::invalid_argument);
  EXPECT_THROW(sgd.Apply(first), std::invalid_argument);  // pose 0 again
}

}  // namespace
}  // namespace loopbench
