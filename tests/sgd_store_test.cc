// SGD's constraint store (sgd/constraint_store.h): built from a Problem2D or streamed from the Manhattan
// generator, the same bits; SGD on it the same as SGD on the problem; bad constraints rejected by name.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "loopbench/model/chi2.h"
#include "loopbench/sgd/constraint_store.h"
#include "loopbench/sgd/olson.h"
#include "loopbench/sim/manhattan.h"

namespace loopbench {
namespace {

ManhattanOptions SmallWorld(bool newer_first) {
  ManhattanOptions o;
  o.poses = 1500;
  o.seed = 11;
  o.newer_first = newer_first;
  o.extra_rotation_sigma = 0.05;
  return o;
}

// The message of the std::invalid_argument that f throws ("" when it throws none).
template <typename F>
std::string InvalidArgument(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(SgdConstraintStore, StreamedWorldEqualsTheStoreOfGeneratedProblem) {
  for (bool newer_first : {false, true}) {
    const ManhattanOptions o = SmallWorld(newer_first);
    const ManhattanWorld world = GenerateManhattan(o);
    ManhattanStats streamed_stats;
    const SgdConstraintStore streamed = GenerateManhattanSgdStore(o, &streamed_stats);
    std::vector<int> by_rank;
    const SgdConstraintStore built = SgdConstraintStore::FromProblem(world.problem, &by_rank);
    EXPECT_TRUE(streamed == built) << "newer_first " << newer_first;
    EXPECT_EQ(streamed.num_poses(), o.poses);
    EXPECT_EQ(streamed.num_constraints(), static_cast<std::int64_t>(world.problem.edges.size()));
    EXPECT_EQ(streamed_stats.ToJson(), world.stats.ToJson());
    for (int r = 0; r < o.poses; ++r) ASSERT_EQ(by_rank[r], r);  // the generator's ids are its indices
    // Closures stored newer -> older are turned round, each with its own information; older -> newer
    // keeps the generator's one matrix.
    const std::int64_t closures = world.stats.loop_closures;
    EXPECT_EQ(streamed.num_inverted(), newer_first ? closures : 0);
    if (newer_first) {
      EXPECT_GT(streamed.num_information_matrices(), 1);
    } else {
      EXPECT_EQ(streamed.num_information_matrices(), 1);
    }
  }
}

TEST(SgdConstraintStore, DifferentWorldsGiveDifferentStores) {
  ManhattanOptions other = SmallWorld(false);
  other.seed = 12;
  EXPECT_FALSE(GenerateManhattanSgdStore(SmallWorld(false)) == GenerateManhattanSgdStore(other));
}

TEST(SgdConstraintStore, SgdOnTheStreamedStoreMatchesSgdOnTheProblemBitForBit) {
  const ManhattanOptions o = SmallWorld(false);
  ManhattanWorld world = GenerateManhattan(o);
  SgdConstraintStore store = GenerateManhattanSgdStore(o);
  EXPECT_EQ(Chi2(store), Chi2(world.problem));
  SgdOptions options;
  options.stopping.max_iterations = 6;
  const IterativeSummary on_problem = SolveSgd(options, &world.problem);
  std::size_t state_bytes = 0;
  const IterativeSummary on_store = SolveSgd(options, &store, &state_bytes);
  ASSERT_EQ(on_store.trace.size(), on_problem.trace.size());
  for (size_t i = 0; i < on_store.trace.size(); ++i)
    EXPECT_EQ(on_store.trace[i].chi2, on_problem.trace[i].chi2);
  EXPECT_EQ(on_store.final_chi2, on_problem.final_chi2);
  EXPECT_LT(on_store.final_chi2, 0.5 * on_store.initial_chi2);
  for (int i = 0; i < o.poses; ++i) {
    const SE2& x = world.problem.poses[i].estimate;
    ASSERT_EQ(store.poses()[i][0], x.x());
    ASSERT_EQ(store.poses()[i][1], x.y());
    ASSERT_EQ(store.poses()[i][2], x.theta());
  }
  // The incremental state's own memory: the weights and the tree, 72 bytes a pose, nothing a constraint.
  EXPECT_EQ(state_bytes, 72u * (o.poses + 1));
}

TEST(SgdConstraintStore, EachStateRunsOnTheStoreAsOnTheProblem) {
  for (SgdOptions::State state : {SgdOptions::State::kGlobal, SgdOptions::State::kRelative}) {
    ManhattanOptions o = SmallWorld(false);
    o.poses = 300;
    ManhattanWorld world = GenerateManhattan(o);
    SgdConstraintStore store = GenerateManhattanSgdStore(o);
    SgdOptions options;
    options.state = state;
    options.order = SgdOptions::Order::kShuffled;
    options.stopping.max_iterations = 4;
    const IterativeSummary on_problem = SolveSgd(options, &world.problem);
    const IterativeSummary on_store = SolveSgd(options, &store);
    EXPECT_EQ(on_store.final_chi2, on_problem.final_chi2) << ToString(state);
    EXPECT_LT(on_store.final_chi2, on_store.initial_chi2) << ToString(state);
  }
}

TEST(SgdConstraintStore, KeepsEachDistinctInformationOnceAndIndexesOnlyWhenThereAreSeveral) {
  SgdConstraintStore store;
  for (int i = 0; i < 4; ++i) store.AddPose(SE2(i, 0, 0));
  const Matrix3 a = Matrix3::Identity() * 10, b = Matrix3::Identity() * 3;
  store.AddConstraint(0, 1, SE2(1, 0, 0), a);
  store.AddConstraint(1, 2, SE2(1, 0, 0), a);
  const std::size_t one_matrix = store.Bytes();
  store.AddConstraint(2, 3, SE2(1, 0, 0), b);
  store.AddConstraint(0, 3, SE2(3, 0, 0), a);
  EXPECT_EQ(store.num_information_matrices(), 2);
  EXPECT_EQ(store.information(0), a);
  EXPECT_EQ(store.information(1), a);
  EXPECT_EQ(store.information(2), b);
  EXPECT_EQ(store.information(3), a);
  EXPECT_GE(store.Bytes(), one_matrix + 4 * sizeof(std::uint32_t));
}

TEST(SgdConstraintStore, TurnsAConstraintGivenHigherFirstRound) {
  SgdConstraintStore store;
  store.AddPose(SE2());
  store.AddPose(SE2(1, 1, 0.5));
  const SE2 z(1.0, 0.5, 0.3);
  Matrix3 info = Matrix3::Identity();
  info(0, 0) = 4;
  store.AddConstraint(1, 0, z, info);
  const SgdConstraint& c = store.constraint(0);
  EXPECT_EQ(c.a, 0);
  EXPECT_EQ(c.b, 1);
  const SE2 back = SE2(c.x, c.y, c.theta) * z;  // z'^-1 = z
  EXPECT_NEAR(back.x(), 0.0, 1e-15);
  EXPECT_NEAR(back.y(), 0.0, 1e-15);
  EXPECT_NEAR(back.theta(), 0.0, 1e-15);
  EXPECT_EQ(store.num_inverted(), 1);
  // chi2 is that of the constraint as written, to first order: equal at the measurement's optimum.
  const SE2 p1 = Inverse(z);
  store.poses()[1] = {p1.x(), p1.y(), p1.theta()};
  EXPECT_NEAR(Chi2(store), 0.0, 1e-24);
}

TEST(SgdConstraintStore, RejectsBadConstraintsWithTheirIndexAndWhy) {
  SgdConstraintStore store;
  store.AddPose(SE2());
  store.AddPose(SE2(1, 0, 0));
  store.AddConstraint(0, 1, SE2(1, 0, 0), Matrix3::Identity());
  const std::string unknown =
      InvalidArgument([&] { store.AddConstraint(1, 7, SE2(1, 0, 0), Matrix3::Identity()); });
  EXPECT_NE(unknown.find("constraint 1 (1 -> 7)"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("pose 7 is unknown"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("2 poses"), std::string::npos) << unknown;
  EXPECT_NE(InvalidArgument([&] { store.AddConstraint(-1, 0, SE2(), Matrix3::Identity()); }).find("pose -1"),
            std::string::npos);
  EXPECT_NE(InvalidArgument([&] { store.AddConstraint(1, 1, SE2(), Matrix3::Identity()); }).find("itself"),
            std::string::npos);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(InvalidArgument([&] {
              store.AddConstraint(0, 1, SE2(nan, 0, 0), Matrix3::Identity());
            }).find("measurement is not finite"),
            std::string::npos);
  Matrix3 bad = Matrix3::Identity();
  bad(2, 2) = std::numeric_limits<double>::infinity();
  EXPECT_NE(InvalidArgument([&] { store.AddConstraint(0, 1, SE2(), bad); }).find("information is not finite"),
            std::string::npos);
  EXPECT_NE(InvalidArgument([&] { store.AddPose(SE2(0, nan, 0)); }).find("pose 2 estimate is not finite"),
            std::string::npos);
  EXPECT_EQ(store.num_constraints(), 1);  // nothing half-added
  EXPECT_EQ(store.num_poses(), 2);
}

TEST(SgdConstraintStore, StreamingKeepsTheGeneratorsBadOptionsError) {
  ManhattanOptions o;
  o.poses = 1;
  EXPECT_NE(InvalidArgument([&] { GenerateManhattanSgdStore(o); }).find("poses must be at least 2"),
            std::string::npos);
}

}  // namespace
}  // namespace loopbench
