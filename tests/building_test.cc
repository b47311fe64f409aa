#include "loopbench/sim/building.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "loopbench/io/g2o.h"
#include "loopbench/model/chi2.h"
#include "loopbench/model/validate.h"

namespace loopbench {
namespace {

const BuildingWorld& DefaultWorld() {
  static const BuildingWorld world = GenerateBuilding(BuildingOptions{});
  return world;
}

Problem2D AtTruth(const BuildingWorld& world) {
  Problem2D truth = world.problem;
  for (size_t i = 0; i < truth.poses.size(); ++i) truth.poses[i].estimate = world.true_poses[i];
  for (size_t i = 0; i < truth.points.size(); ++i) truth.points[i].estimate = world.true_landmarks[i];
  return truth;
}

std::string G2oText(const Problem2D& problem) {
  std::ostringstream out;
  WriteG2o(problem, out);
  return out.str();
}

// An independent segment test (parametric, not orientation signs): do p-q and a-b share a point?
bool SegmentsMeet(const Vector2& p, const Vector2& q, const Vector2& a, const Vector2& b) {
  const Vector2 r = q - p, s = b - a;
  const double denom = r.x() * s.y() - r.y() * s.x();
  const Vector2 ap = a - p;
  if (std::abs(denom) < 1e-12) {  // parallel: meet only if collinear and overlapping
    if (std::abs(ap.x() * r.y() - ap.y() * r.x()) > 1e-12) return false;
    const double t0 = ap.dot(r) / r.dot(r), t1 = (b - p).dot(r) / r.dot(r);
    return std::max(t0, t1) >= 0 && std::min(t0, t1) <= 1;
  }
  const double t = (ap.x() * s.y() - ap.y() * s.x()) / denom;
  const double u = (ap.x() * r.y() - ap.y() * r.x()) / denom;
  return t >= -1e-12 && t <= 1 + 1e-12 && u >= -1e-12 && u <= 1 + 1e-12;
}

TEST(Building, CountsNearTheDlrTargets) {
  const BuildingWorld& w = DefaultWorld();
  const BuildingStats& s = w.stats;
  EXPECT_EQ(s.rooms, 29);
  EXPECT_EQ(s.rooms_visited, 29);
  EXPECT_GE(s.landmarks, 600);
  EXPECT_LE(s.landmarks, 850);
  EXPECT_GE(s.steps, 3000);
  EXPECT_LE(s.steps, 3600);
  EXPECT_GE(s.path_length, 480);
  EXPECT_LE(s.path_length, 530);
  EXPECT_EQ(static_cast<int>(w.problem.poses.size()), s.poses);
  EXPECT_EQ(static_cast<int>(w.problem.points.size()), s.landmarks);
  EXPECT_EQ(static_cast<int>(w.problem.edges.size()), s.steps);
  EXPECT_EQ(static_cast<int>(w.problem.observations.size()), s.observations);
  EXPECT_EQ(w.true_poses.size(), w.problem.poses.size());
  EXPECT_EQ(w.true_landmarks.size(), w.problem.points.size());
  // Path length from the true poses, independently of the generator's sum.
  double length = 0;
  for (size_t k = 1; k < w.true_poses.size(); ++k)
    length += (w.true_poses[k].translation() - w.true_poses[k - 1].translation()).norm();
  EXPECT_NEAR(length, s.path_length, 1e-6);
  // The path stays in the 60 m x 45 m building and ends near its start (a closed tour).
  for (const SE2& x : w.true_poses) {
    EXPECT_GT(x.x(), 0);
    EXPECT_LT(x.x(), 60);
    EXPECT_GT(x.y(), 0);
    EXPECT_LT(x.y(), 45);
  }
  EXPECT_LT((w.true_poses.back().translation() - w.true_poses.front().translation()).norm(), 1.0);
  EXPECT_GT(s.mean_observations_per_step, 2.0);
  EXPECT_LT(s.mean_observations_per_step, 10.0);
  EXPECT_LE(s.max_observation_range, 4.0 + 1e-9);
}

TEST(Building, SameSeedSameBitsDifferentSeedDifferentWorld) {
  BuildingOptions o;
  o.seed = 7;
  const std::string a = G2oText(GenerateBuilding(o).problem), b = G2oText(GenerateBuilding(o).problem);
  EXPECT_EQ(a, b);
  o.seed = 8;
  EXPECT_NE(a, G2oText(GenerateBuilding(o).problem));
  EXPECT_EQ(FloorPlanJson(GenerateBuilding(o).plan).dump(), FloorPlanJson(DefaultWorld().plan).dump());
}

TEST(Building, NoObservationThroughAWall) {
  const BuildingWorld& w = DefaultWorld();
  ASSERT_FALSE(w.plan.walls.empty());
  for (const Observation& ob : w.problem.observations) {
    const Vector2 from = w.true_poses[ob.pose].translation(), to = w.true_landmarks[ob.point];
    for (const Segment& wall : w.plan.walls) {
      ASSERT_FALSE(SegmentsMeet(from, to, wall.a, wall.b))
          << "pose " << ob.pose << " sees landmark " << ob.point << " through the wall ("
          << wall.a.transpose() << ") - (" << wall.b.transpose() << ")";
    }
  }
  // The test's routine agrees with the generator's on a few hand cases.
  EXPECT_FALSE(Occluded(w.plan, Vector2(9, 7), Vector2(9, 3)));       // through a door gap (x = 9)
  EXPECT_TRUE(Occluded(w.plan, Vector2(10.5, 7), Vector2(10.5, 3)));  // beside it
}

TEST(Building, EveryLandmarkObservedAtLeastTwiceAndWithinTheSensorCone) {
  const BuildingWorld& w = DefaultWorld();
  std::vector<int> degree(w.problem.points.size(), 0);
  for (const Observation& ob : w.problem.observations) {
    ++degree[ob.point];
    const Vector2 rel = InverseTransformPoint(w.true_poses[ob.pose], w.true_landmarks[ob.point]);
    EXPECT_LE(rel.norm(), 4.0 + 1e-9);
    EXPECT_LE(std::abs(std::atan2(rel.y(), rel.x())), M_PI / 4 + 1e-9);
  }
  EXPECT_GE(*std::min_element(degree.begin(), degree.end()), 2);
  EXPECT_EQ(*std::max_element(degree.begin(), degree.end()), w.stats.largest_landmark_degree);
}

TEST(Building, Chi2AtTheTruthMatchesTheNumberOfResiduals) {
  const BuildingWorld& w = DefaultWorld();
  const Chi2Breakdown chi2 = EvaluateChi2(AtTruth(w));
  const double odometry_dof = 3.0 * static_cast<double>(w.problem.edges.size());
  const double observation_dof = 2.0 * static_cast<double>(w.problem.observations.size());
  // chi-square with k degrees of freedom: mean k, sd sqrt(2k); allow 5 sd.
  EXPECT_NEAR(chi2.pose_edges, odometry_dof, 5 * std::sqrt(2 * odometry_dof));
  EXPECT_NEAR(chi2.observations, observation_dof, 5 * std::sqrt(2 * observation_dof));
  // Dead reckoning is far worse than the truth (the odometry drifts).
  EXPECT_GT(Chi2(w.problem), 10 * chi2.total());
}

TEST(Building, ProblemValidatesAndRoundTripsThroughG2o) {
  const BuildingWorld& w = DefaultWorld();
  EXPECT_NO_THROW(Validate(w.problem));
  std::istringstream in(G2oText(w.problem));
  const Problem2D back = ReadG2o(in, "building");
  EXPECT_EQ(back.poses.size(), w.problem.poses.size());
  EXPECT_EQ(back.points.size(), w.problem.points.size());
  EXPECT_EQ(back.observations.size(), w.problem.observations.size());
}

TEST(Building, FloorPlanJsonHasWallsAndDoors) {
  const BuildingPlan plan = MakeBuildingPlan();
  EXPECT_EQ(plan.rooms.size(), 29u);
  EXPECT_EQ(plan.doors.size(), 29u);
  const nlohmann::json j = FloorPlanJson(plan);
  ASSERT_TRUE(j.contains("walls") && j["walls"].is_array());
  EXPECT_EQ(j["walls"].size(), plan.walls.size());
  EXPECT_EQ(j["doors"].size(), 29u);
  for (const auto& wall : j["walls"]) EXPECT_EQ(wall.size(), 4u);
}

TEST(Building, LapsDriveTheSameTourAgain) {
  const BuildingWorld& one = DefaultWorld();
  BuildingOptions o;
  o.laps = 2;
  const BuildingWorld two = GenerateBuilding(o);
  const size_t lap = one.true_poses.size() - 1;  // steps per lap
  ASSERT_EQ(two.true_poses.size(), 2 * lap + 1);
  EXPECT_EQ(two.stats.steps, 2 * one.stats.steps);
  EXPECT_NEAR(two.stats.path_length, 2 * one.stats.path_length, 1e-9 * one.stats.path_length);
  EXPECT_EQ(two.stats.rooms_visited, one.stats.rooms_visited);
  // The second lap is the first moved by the tour's closing gap (the tour is closed: a few centimetres).
  double gap = 0;
  for (size_t j = 0; j <= lap; ++j) {
    EXPECT_EQ(two.true_poses[j].translation(), one.true_poses[j].translation());
    const SE2& a = two.true_poses[lap + j];
    const SE2& b = one.true_poses[j];
    gap = std::max(gap, (a.translation() - b.translation()).norm());
    EXPECT_NEAR(std::remainder(a.theta() - b.theta(), 2 * M_PI), 0.0, 1e-6);
  }
  EXPECT_LT(gap, 0.1);
  // Every marker of the one-lap map is seen again; markers seen once per lap now pass min_observations.
  EXPECT_GE(two.stats.landmarks, one.stats.landmarks);
  EXPECT_LE(two.stats.landmarks, one.stats.markers_placed);
  EXPECT_EQ(two.problem.poses.size(), two.true_poses.size());
}

// Path length (m along the true poses) at which the robot is first inside a room; -1 if never.
double PathToFirstRoom(const BuildingWorld& world) {
  double length = 0;
  for (size_t j = 0; j < world.true_poses.size(); ++j) {
    if (j > 0) length += (world.true_poses[j].translation() - world.true_poses[j - 1].translation()).norm();
    const Vector2 t = world.true_poses[j].translation();
    for (const BuildingRoom& r : world.plan.rooms) {
      if ((t.array() > r.bounds.min.array()).all() && (t.array() < r.bounds.max.array()).all()) return length;
    }
  }
  return -1;
}

TEST(Building, CorridorsFirstDrivesTheWholeCorridorTourBeforeAnyRoom) {
  const BuildingWorld& plain = DefaultWorld();
  BuildingOptions o;
  o.corridors_first = true;
  const BuildingWorld first = GenerateBuilding(o);
  double tour = 0;  // the corridor tour's length, before its corners are rounded
  for (size_t e = 0; e + 1 < first.plan.tour.size(); ++e)
    tour += (first.plan.tour[e + 1] - first.plan.tour[e]).norm();
  EXPECT_EQ(first.stats.rooms_visited, plain.stats.rooms_visited);
  EXPECT_NEAR(first.stats.path_length, plain.stats.path_length + tour,
              0.01 * tour);  // the corners cut a little
  EXPECT_GT(PathToFirstRoom(first), 0.98 * tour);
  EXPECT_LT(PathToFirstRoom(plain), 0.1 * tour);
  EXPECT_FALSE(first.problem.poses.empty());
  EXPECT_EQ(first.problem.poses.size(), first.true_poses.size());
}

TEST(Building, InvalidOptionsThrow) {
  BuildingOptions o;
  o.step_length = 0;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_FALSE(why.empty());
  EXPECT_THROW(GenerateBuilding(o), std::invalid_argument);
  o = BuildingOptions{};
  o.sigma_along = -1;
  EXPECT_FALSE(o.IsValid(nullptr));
  for (int laps : {0, 21}) {
    o = BuildingOptions{};
    o.laps = laps;
    EXPECT_FALSE(o.IsValid(&why));
    EXPECT_NE(why.find("laps"), std::string::npos);
  }
}

}  // namespace
}  // namespace loopbench
