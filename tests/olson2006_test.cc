// experiments/olson2006: the maps judged against the optimum (quality.h) on a square whose optimum is known
// by hand, the snapshots at the panels' time budgets, and the quality block Run writes for a small world.

#include "olson2006.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "loopbench/geometry/angles.h"
#include "loopbench/model/chi2.h"
#include "quality.h"
#include "test_problems.h"

namespace loopbench {
namespace {

using nlohmann::json;

// chi2 written out from the definition, independently of model/chi2.h: per edge the error of the pose of
// `to` seen from `from` against the measurement, e = (R_z^T (R_i^T (t_j - t_i) - t_z), theta_j - theta_i -
// theta_z wrapped), weighted by the edge's information.
double HandChi2(const Problem2D& p) {
  double sum = 0.0;
  for (const PoseEdge& e : p.edges) {
    const SE2 &xi = p.poses[e.from].estimate, &xj = p.poses[e.to].estimate, &z = e.measurement;
    const Vector2 seen = xi.rotation().transpose() * (xj.translation() - xi.translation());
    Vector3 error;
    error.head<2>() = z.rotation().transpose() * (seen - z.translation());
    error.z() = NormalizeAngle(xj.theta() - xi.theta() - z.theta());
    sum += error.dot(e.information * error);
  }
  return sum;
}

olson2006::BudgetSnapshots::Snapshot At(const Problem2D& map) {
  olson2006::BudgetSnapshots::Snapshot s;
  s.budget_seconds = 1.0;
  s.at = {7, 1.25, Chi2(map)};
  s.map = map;
  s.taken = true;
  return s;
}

// The stiff square: the closure's position error delta is shared by the four sides at the optimum, so chi2*
// = w |delta|^2 / 4 and the start (all of it on one side) is 3/4 w |delta|^2 above it; 3 free poses, 9 dof.
TEST(Olson2006Quality, RigidMotionOfTheOptimumCostsNothingAndTheStartCostsWhatTheHandSays) {
  const testing::StiffSquareLoop square;
  const Problem2D start = square.Make();
  const Problem2D optimum = testing::CeresSolution(start);
  ASSERT_NEAR(Chi2(optimum), square.Optimum(), 1e-5 * square.Optimum());  // rotations stiff, not rigid

  Problem2D moved = optimum;
  const SE2 motion(12.0, -3.5, 0.8);
  for (PoseVertex& v : moved.poses) v.estimate = motion * v.estimate;
  const json rigid = olson2006::SnapshotQuality(At(moved), optimum, nullptr);
  EXPECT_NEAR(rigid["delta_chi2"].get<double>(), 0.0, 1e-9 * square.Optimum());
  EXPECT_NEAR(rigid["rms_to_optimum_m"].get<double>(), 0.0, 1e-12);
  EXPECT_EQ(rigid["dof"], 9);
  EXPECT_EQ(rigid["iteration"], 7);
  EXPECT_EQ(rigid["budget_seconds"], 1.0);
  EXPECT_TRUE(rigid["rms_to_truth_m"].is_null());

  const json from_start = olson2006::SnapshotQuality(At(start), optimum, &moved);
  const double excess = 0.75 * square.w * square.delta.squaredNorm();
  EXPECT_NEAR(from_start["delta_chi2"].get<double>(), excess, 1e-5 * excess);
  EXPECT_NEAR(from_start["delta_chi2_per_dof"].get<double>(), excess / 9, 1e-5 * excess);
  EXPECT_GT(from_start["rms_to_optimum_m"].get<double>(), 0.01);
  EXPECT_NEAR(from_start["rms_to_truth_m"].get<double>(), from_start["rms_to_optimum_m"].get<double>(), 1e-9);

  Problem2D bent = optimum;
  bent.poses[2].estimate = bent.poses[2].estimate * SE2(0.03, -0.02, 0.01);
  const json q = olson2006::SnapshotQuality(At(bent), optimum, nullptr);
  EXPECT_NEAR(q["delta_chi2"].get<double>(), HandChi2(bent) - HandChi2(optimum), 1e-9 * HandChi2(bent));
  EXPECT_GT(q["delta_chi2"].get<double>(), 0.0);
}

TEST(Olson2006Quality, SnapshotsKeepTheStateAtTheFirstRowPastEachBudget) {
  Problem2D p = testing::StiffSquareLoop().Make();
  olson2006::BudgetSnapshots snapshots({0.5, 2.0, 10.0}, &p);
  const double seconds[] = {0.0, 0.3, 0.6, 1.5, 2.5};
  for (int i = 0; i < 5; ++i) {
    p.poses[1].estimate = SE2(i, 0.0, 0.0);  // iteration i's estimate
    snapshots.Observe({i, seconds[i], 0.0});
  }
  p.poses[1].estimate = SE2(9.0, 0.0, 0.0);  // not observed: Finish takes the final estimate
  snapshots.Finish({5, 2.7, 0.0});
  const auto& s = snapshots.snapshots();
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].at.iteration, 2);
  EXPECT_EQ(s[0].map.poses[1].estimate.x(), 2.0);
  EXPECT_EQ(s[1].at.iteration, 4);
  EXPECT_EQ(s[1].map.poses[1].estimate.x(), 4.0);
  EXPECT_EQ(s[2].at.iteration, 5);  // the run stopped before 10 s
  EXPECT_EQ(s[2].map.poses[1].estimate.x(), 9.0);
  EXPECT_EQ(s[2].budget_seconds, 10.0);
}

TEST(Olson2006Quality, EqualTimeBudgetsAreATwentiethRoundedDownAndTheWhole) {
  EXPECT_EQ(olson2006::EqualTimeBudgets(20.0), (std::vector<double>{1.0, 20.0}));
  EXPECT_EQ(olson2006::EqualTimeBudgets(60.0), (std::vector<double>{2.0, 60.0}));
  const std::vector<double> one = olson2006::EqualTimeBudgets(1.0);
  EXPECT_NEAR(one[0], 0.05, 1e-15);
  EXPECT_NEAR(olson2006::EqualTimeBudgets(0.3)[0], 0.01, 1e-15);
}

// Run's comparison on a 40-pose world: the quality block agrees with the rest of the file.
TEST(Olson2006Run, WritesAQualityBlockThatAgreesWithTheTraces) {
  const std::string out = ::testing::TempDir() + "/olson2006_test_quality";
  std::filesystem::remove_all(out);
  olson2006::Options o;
  o.poses = 40;
  o.seconds_per_engine = 0.002;
  o.parts = {"compare"};
  o.out_dir = out;
  ASSERT_TRUE(o.IsValid(nullptr));
  const std::string summary = olson2006::Run(o);
  EXPECT_NE(summary.find("| manhattan40_seed1 | dead reckoning |"), std::string::npos);
  std::ifstream in(out + "/comparison_manhattan40_seed1.json");
  const json c = json::parse(in);
  const json& q = c["quality"];
  const double chi2_star = c["chi2_star"].get<double>();
  EXPECT_TRUE(q["optimum"]["converged"].get<bool>());
  EXPECT_NEAR(q["optimum"]["chi2_star"].get<double>(), chi2_star, 1e-12 * chi2_star);
  const json& dr = q["dead_reckoning"];
  EXPECT_EQ(dr["dof"], 3 * 39);
  EXPECT_NEAR(dr["delta_chi2"].get<double>(), c["initial_chi2"].get<double>() - chi2_star, 1e-9 * chi2_star);
  EXPECT_EQ(dr["rms_to_truth_m"], c["rms_position_error_dead_reckoning_m"]);
  EXPECT_EQ(q["budgets_seconds"], json({1e-4, 0.002}));
  for (const char* engine : {"gauss-seidel", "mlr", "sgd"}) {
    const json& e = c["engines"][engine];
    const json& maps = q["engines"][engine];
    ASSERT_EQ(maps.size(), 2u) << engine;
    EXPECT_EQ(maps[1]["iteration"], e["iterations"]) << engine;
    EXPECT_NEAR(maps[1]["chi2"].get<double>(), e["final_chi2"].get<double>(), 1e-9 * chi2_star) << engine;
    EXPECT_LE(maps[0]["iteration"].get<int>(), maps[1]["iteration"].get<int>()) << engine;
    for (const json& m : maps) {
      EXPECT_TRUE(m["seconds"].get<double>() >= m["budget_seconds"].get<double>() ||
                  m["iteration"] == e["iterations"])
          << engine;
      EXPECT_GE(m["delta_chi2"].get<double>(), -1e-9 * chi2_star) << engine;
    }
  }
  EXPECT_GE(q["sgd_then_ceres"]["delta_chi2"].get<double>(), -1e-9 * chi2_star);
  EXPECT_FALSE(q["ceres_from_start"].is_null());
}

}  // namespace
}  // namespace loopbench
