// The million-landmark world (sim/million.h) at small scale: determinism, the schedule, the sensor
// against a brute-force check over every wall, the noise statistics, option checks and the CLI.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <set>
#include <stdexcept>

#include "loopbench/geometry/angles.h"
#include "loopbench/io/g2o.h"
#include "loopbench/model/chi2.h"
#include "loopbench/model/residuals.h"
#include "loopbench/sim/million.h"

namespace loopbench {
namespace {

MillionOptions Small(int towers, int stories, std::uint64_t seed = 2) {
  MillionOptions o;
  o.towers = towers;
  o.stories = stories;
  o.seed = seed;
  return o;
}

// Every step of a world, kept (small worlds only).
std::vector<MillionStep> AllSteps(MillionWorld& world) {
  std::vector<MillionStep> steps;
  MillionStep s;
  while (world.Next(&s)) steps.push_back(s);
  return steps;
}

struct Wall {
  Vector2 a, b;
};

std::vector<Wall> Walls(const nlohmann::json& plan) {
  std::vector<Wall> walls;
  for (const auto& w : plan.at("walls")) walls.push_back({Vector2(w[0], w[1]), Vector2(w[2], w[3])});
  return walls;
}

double Orient(const Vector2& a, const Vector2& b, const Vector2& c) {
  return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
}

// Proper or touching intersection of two segments (the walls are never collinear with a sight line here).
bool Crosses(const Vector2& p, const Vector2& q, const Wall& w) {
  const double o1 = Orient(p, q, w.a), o2 = Orient(p, q, w.b), o3 = Orient(w.a, w.b, p),
               o4 = Orient(w.a, w.b, q);
  return o1 * o2 <= 0 && o3 * o4 <= 0;
}

TEST(MillionWorld, SameOptionsGiveTheSameStepsBitForBit) {
  MillionWorld a(Small(1, 2)), b(Small(1, 2)), c(Small(1, 2, 3));
  MillionStep sa, sb, sc;
  bool differs = false;
  for (int k = 0; k < 6000; ++k) {
    ASSERT_TRUE(a.Next(&sa));
    ASSERT_TRUE(b.Next(&sb));
    ASSERT_TRUE(c.Next(&sc));
    ASSERT_EQ(sa.true_pose.x(), sb.true_pose.x());
    ASSERT_EQ(sa.odometry().theta(), sb.odometry().theta());
    ASSERT_EQ(sa.odometry_information(), sb.odometry_information());
    ASSERT_EQ(sa.observations.size(), sb.observations.size());
    for (size_t i = 0; i < sa.observations.size(); ++i) {
      ASSERT_EQ(sa.observations[i].point, sb.observations[i].point);
      ASSERT_EQ(sa.observations[i].measurement, sb.observations[i].measurement);
      ASSERT_EQ(sa.observations[i].information, sb.observations[i].information);
    }
    differs = differs || sa.odometry().x() != sc.odometry().x();
  }
  EXPECT_TRUE(differs) << "another seed should give other noise";
  EXPECT_EQ(a.stats().landmarks, b.stats().landmarks);
}

TEST(MillionWorld, ThreeStoriesFollowTheScheduleAndReturnToTheStart) {
  MillionWorld world(Small(1, 3));
  const std::vector<MillionStep> steps = AllSteps(world);
  const MillionStats& st = world.stats();
  EXPECT_EQ(static_cast<int>(steps.size()), world.total_poses());
  EXPECT_EQ(st.poses, world.total_poses());
  EXPECT_GE(world.landmarks_per_story(), 2400);
  EXPECT_LE(world.landmarks_per_story(), 2800);

  // Visits end at waypoints; the transfer home is the last waypoint.
  std::vector<int> visit_levels, visit_steps;
  int last = 0;
  for (const MillionStep& s : steps) {
    if (!s.waypoint) continue;
    visit_levels.push_back(s.level);
    visit_steps.push_back(s.pose - last);
    last = s.pose;
  }
  ASSERT_EQ(visit_levels.size(), 10u);
  visit_levels.pop_back();
  visit_steps.pop_back();
  EXPECT_EQ(visit_levels, (std::vector<int>{0, 1, 2, 0, 0, 1, 2, 1, 0}));  // up, down by tens, up, 1, 0
  EXPECT_EQ(st.story_visits, 9);
  for (int n : visit_steps) {
    EXPECT_GT(n, 3900);  // half a loop of about 8,400 steps
    EXPECT_LT(n, 4700);
  }

  // Elevator rides: no planar motion, a new level; every other step moves at most one step length.
  int rides = 0;
  for (size_t k = 1; k < steps.size(); ++k) {
    const double moved = (steps[k].true_pose.translation() - steps[k - 1].true_pose.translation()).norm();
    if (steps[k].elevator) {
      ++rides;
      EXPECT_EQ(moved, 0.0);
      EXPECT_EQ(steps[k].true_pose.theta(), steps[k - 1].true_pose.theta());
      EXPECT_NE(steps[k].level, steps[k - 1].level);
    } else {
      EXPECT_EQ(steps[k].level, steps[k - 1].level) << k;
      EXPECT_LE(moved, 0.275) << k;
      EXPECT_LE(std::abs(NormalizeAngle(steps[k].true_pose.theta() - steps[k - 1].true_pose.theta())),
                std::numbers::pi / 4 + 1e-9)
          << k;
    }
  }
  EXPECT_EQ(rides, 7);  // 0-1, 1-2, 2-0, 0-1, 1-2, 2-1, 1-0 (none between the two visits of 0)
  EXPECT_EQ(st.elevator_rides, rides);
  EXPECT_LT((steps.back().true_pose.translation() - steps.front().true_pose.translation()).norm(), 1e-9);
  EXPECT_NEAR(NormalizeAngle(steps.back().true_pose.theta() - steps.front().true_pose.theta()), 0, 1e-9);

  // Landmarks: ids by first sighting, each story's own, nearly all of each story seen.
  int next_id = 0;
  std::map<int, int> per_level;
  for (const MillionStep& s : steps) {
    for (const Observation& o : s.observations) {
      ASSERT_LE(o.point, next_id);
      if (o.point == next_id) {
        ++next_id;
        ++per_level[world.LandmarkLevel(o.point)];
      }
      EXPECT_EQ(world.LandmarkLevel(o.point), s.level);
    }
  }
  EXPECT_EQ(next_id, st.landmarks);
  for (int level = 1; level < 3; ++level) {
    EXPECT_GE(per_level[level], world.landmarks_per_story() - 30) << level;
    EXPECT_LE(per_level[level], world.landmarks_per_story()) << level;
  }
  EXPECT_GE(per_level[0], world.landmarks_per_story() - 30);
  const double per_step = static_cast<double>(st.observations) / st.poses;
  EXPECT_GT(per_step, 3.0);
  EXPECT_LT(per_step, 5.0);
}

TEST(MillionWorld, ObservationsAreExactlyTheLandmarksInViewBehindNoWall) {
  for (const int tower_count : {1, 2}) {
    MillionWorld world(Small(tower_count, 2));
    const MillionOptions o = Small(tower_count, 2);
    const double half_fov = o.sensor_fov_degrees * std::numbers::pi / 360;
    std::map<std::pair<int, int>, std::vector<Wall>> walls;
    std::map<std::pair<int, int>, std::vector<Vector2>> landmarks;
    MillionStep s;
    int checked = 0;
    while (world.Next(&s)) {
      std::set<std::pair<double, double>> observed;
      for (const Observation& obs : s.observations) {
        const Vector2 l = world.TrueLandmark(obs.point);
        const Vector2 rel = InverseTransformPoint(s.true_pose, l);
        EXPECT_LE(rel.norm(), o.sensor_range + 1e-12);
        EXPECT_LE(std::abs(std::atan2(rel.y(), rel.x())), half_fov + 1e-12);
        observed.insert({l.x(), l.y()});
      }
      if (s.pose % 53 != 0) continue;
      // Brute force over all walls and landmarks of the level (and the neighbour's corridor share).
      std::vector<std::pair<int, int>> keys{{s.tower, s.story}};
      if (s.story == 0 && s.tower + 1 < tower_count) keys.push_back({s.tower + 1, 0});
      if (s.story == 0 && s.tower > 0) keys.push_back({s.tower - 1, 0});
      std::vector<Wall> all_walls;
      std::vector<Vector2> all_landmarks;
      for (const auto& key : keys) {
        if (!walls.count(key)) {
          walls[key] = Walls(world.FloorPlanJson(key.first, key.second));
          landmarks[key] = world.StoryLandmarks(key.first, key.second);
        }
        all_walls.insert(all_walls.end(), walls[key].begin(), walls[key].end());
        all_landmarks.insert(all_landmarks.end(), landmarks[key].begin(), landmarks[key].end());
      }
      std::set<std::pair<double, double>> expected;
      for (const Vector2& l : all_landmarks) {
        const Vector2 rel = InverseTransformPoint(s.true_pose, l);
        const double bearing = std::abs(std::atan2(rel.y(), rel.x()));
        if (std::abs(rel.norm() - o.sensor_range) < 1e-9 || std::abs(bearing - half_fov) < 1e-9) continue;
        if (rel.norm() > o.sensor_range || bearing > half_fov) continue;
        bool blocked = false;
        for (const Wall& w : all_walls) blocked = blocked || Crosses(s.true_pose.translation(), l, w);
        if (!blocked) expected.insert({l.x(), l.y()});
      }
      EXPECT_EQ(observed, expected) << "pose " << s.pose;
      ++checked;
    }
    EXPECT_GT(checked, 500);
  }
}

TEST(MillionWorld, NoiseAtTheTruthHasTheChiSquareMeans) {
  MillionWorld world(Small(1, 1));
  MillionStep s;
  SE2 previous;
  double chi2_odometry = 0, chi2_observations = 0, chi2_rides = 0;
  double odometry = 0, observations = 0, rides = 0;
  while (world.Next(&s)) {
    if (s.pose > 0) {
      const Vector3 e = PoseEdgeError(previous, s.true_pose, s.odometry());
      const double c = e.dot(s.odometry_information() * e);
      (s.elevator ? chi2_rides : chi2_odometry) += c;
      ++(s.elevator ? rides : odometry);
      // The information is the exact inverse of a positive definite covariance.
      EXPECT_EQ(s.odometry_information().llt().info(), Eigen::Success);
    }
    for (const Observation& o : s.observations) {
      const Vector2 e = ObservationError(s.true_pose, world.TrueLandmark(o.point), o.measurement);
      chi2_observations += e.dot(o.information * e);
      ++observations;
    }
    previous = s.true_pose;
  }
  ASSERT_GT(odometry, 8000);
  ASSERT_GT(observations, 30000);
  // Means of chi-square with 3 and 2 degrees of freedom; standard errors about 0.03 and 0.01.
  EXPECT_NEAR(chi2_odometry / odometry, 3.0, 0.15);
  EXPECT_NEAR(chi2_observations / observations, 2.0, 0.06);
  EXPECT_EQ(rides, 0);  // one story: no elevator
}

TEST(MillionWorld, ElevatorRidesHaveTheFixedCovariance) {
  MillionWorld world(Small(1, 2));
  MillionStep s;
  int rides = 0;
  while (world.Next(&s)) {
    if (!s.elevator) continue;
    ++rides;
    const MillionOptions o;
    EXPECT_NEAR(s.odometry_information()(0, 0), 1 / (o.elevator_sigma_xy * o.elevator_sigma_xy), 1e-3);
    EXPECT_NEAR(s.odometry_information()(2, 2), 1 / (o.elevator_sigma_theta * o.elevator_sigma_theta), 1e-3);
    EXPECT_LT(s.odometry().translation().norm(), 0.01);
  }
  EXPECT_EQ(rides, 4);
}

TEST(MillionWorld, BadOptionsAreRejectedWithTheirName) {
  auto why = [](MillionOptions o) {
    std::string error;
    EXPECT_FALSE(o.IsValid(&error));
    EXPECT_THROW(MillionWorld{o}, std::invalid_argument);
    return error;
  };
  MillionOptions o;
  EXPECT_TRUE(o.IsValid(nullptr));
  o.towers = 0;
  EXPECT_NE(why(o).find("towers"), std::string::npos);
  o = MillionOptions{};
  o.stories = 0;
  EXPECT_NE(why(o).find("stories"), std::string::npos);
  o = MillionOptions{};
  o.sensor_range = -1;
  EXPECT_NE(why(o).find("sensor_range"), std::string::npos);
  o = MillionOptions{};
  o.sigma_bearing_degrees = std::nan("");
  EXPECT_NE(why(o).find("sigma_bearing"), std::string::npos);
  o = MillionOptions{};
  o.step_length = 2;
  EXPECT_NE(why(o).find("step_length"), std::string::npos);
}

#ifdef LOOPBENCH_CLI
int RunCli(const std::string& args, const std::string& dir) {
  const std::string command = std::string(LOOPBENCH_CLI) + " " + args + " >" + dir + ".out 2>" + dir + ".err";
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(MillionWorld, CliWritesReadableFiles) {
  const std::string dir = ::testing::TempDir() + "/million_world_test_cli";
  std::filesystem::remove_all(dir);
  ASSERT_EQ(RunCli("generate million --seed 5 --towers 1 --stories 1 --out " + dir, dir), 0);
  const Problem2D world = ReadG2oFile(dir + "/world.g2o");
  const Problem2D truth = ReadG2oFile(dir + "/truth.g2o");
  nlohmann::json info;
  std::ifstream(dir + "/world.json") >> info;
  EXPECT_EQ(info["world"], "million");
  EXPECT_EQ(info["options"]["seed"], 5);
  EXPECT_TRUE(info["provenance"].contains("git_sha"));
  EXPECT_EQ(static_cast<int>(world.poses.size()), info["stats"]["p"].get<int>());
  EXPECT_EQ(static_cast<int>(world.points.size()), info["stats"]["n"].get<int>());
  EXPECT_EQ(static_cast<long long>(world.observations.size()), info["stats"]["m"].get<long long>());
  EXPECT_EQ(world.edges.size(), world.poses.size() - 1);
  EXPECT_EQ(truth.poses.size(), world.poses.size());
  EXPECT_NEAR(Chi2(truth), info["chi2_ground_truth"].get<double>(), 1e-6 * Chi2(truth));
  EXPECT_NEAR(Chi2(world), info["chi2_dead_reckoning"].get<double>(), 1e-6 * Chi2(world));
  nlohmann::json plan;
  std::ifstream(dir + "/plan.json") >> plan;
  EXPECT_GT(plan["walls"].size(), 100u);
  EXPECT_EQ(RunCli("generate million --towers 0 --out " + dir, dir), 2);
}
#endif

}  // namespace
}  // namespace loopbench
