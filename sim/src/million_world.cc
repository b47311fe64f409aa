// The million-landmark world's tour (million.h): the schedule of story visits, elevator rides and
// ground-floor transfers, resolved once into events, and Next(), which streams it one step at a time.

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "loopbench/geometry/angles.h"
#include "million_internal.h"
#include "sim_common.h"

namespace loopbench {
namespace {

using million_internal::Event;
using million_internal::kTowerPitch;

constexpr double kCornerRadius = 0.5;
constexpr double kMaxTurnPerStep = std::numbers::pi / 4;

// Poses along the waypoints at the step length closest to `step` that ends exactly at the last one.
std::vector<SE2> SampleRoute(const std::vector<Vector2>& waypoints, double step) {
  const std::vector<sim_internal::PathVertex> path = sim_internal::RoundCorners(waypoints, kCornerRadius);
  double length = 0;
  for (size_t j = 1; j < path.size(); ++j) length += (path[j].p - path[j - 1].p).norm();
  const double steps = std::max(1.0, std::round(length / step));
  std::vector<SE2> poses = sim_internal::SamplePath(path, length / steps * (1 - 1e-12));
  poses.resize(static_cast<size_t>(steps) + 1);
  poses.back() = SE2(path.back().p, path.back().heading);
  return poses;
}

// Where the robot stands between pieces of the schedule, as the schedule is built.
struct Cursor {
  int tower = 0, story = 0;
  bool at_east = true, ccw = true;
  double heading = 0;  // wrapped
};

}  // namespace

MillionWorld::Impl::Impl(const MillionOptions& o)
    : options(o), odometry_rng(Random::Stream(o.seed, 2)), sensor_rng(Random::Stream(o.seed, 3)) {
  Random plan_rng = Random::Stream(o.seed, 1);
  story = million_internal::MakeStoryPlan(plan_rng);
  const double cell = std::max(o.sensor_range, 1.0);
  std::vector<Segment> upper_walls = story.walls;
  upper_walls.push_back(story.passage_floor_wall);
  upper = million_internal::Floor(upper_walls, story.landmarks, cell);

  std::vector<Segment> ground_walls;
  std::vector<Vector2> ground_landmarks;
  for (int t = 0; t < o.towers; ++t) {
    const Vector2 offset(t * kTowerPitch, 0);
    for (const auto& w : story.walls) ground_walls.push_back({w.a + offset, w.b + offset});
    for (const Vector2& p : story.landmarks) ground_landmarks.push_back(p + offset);
    ground_owner.insert(ground_owner.end(), story.landmarks.size(), t);
  }
  million_internal::MakeGroundCorridor(o.towers, plan_rng, &corridor_walls, &ground_landmarks, &ground_owner);
  ground_walls.insert(ground_walls.end(), corridor_walls.begin(), corridor_walls.end());
  ground = million_internal::Floor(ground_walls, ground_landmarks, cell);
  routes[0] = SampleRoute(story.north_half, o.step_length);
  routes[1] = SampleRoute(story.south_half, o.step_length);
  start = routes[0].front();

  // The schedule (million.h), with the turns on the spot it needs.
  Cursor at;
  at.heading = NormalizeAngle(start.theta());
  auto turn_to = [&](Event* e, double heading) {
    e->turn = NormalizeAngle(heading - at.heading);
    if (std::abs(e->turn) < 1e-9) e->turn = 0;
    e->turn_steps = static_cast<int>(std::ceil(std::abs(e->turn) / kMaxTurnPerStep - 1e-9));
  };
  auto ride_to = [&](int k) {
    if (k == at.story) return;
    events.push_back({Event::kRide, at.tower, k, 0, false, 0, 0, 1});
    at.story = k;
  };
  // half: 0 north, 1 south; counter-clockwise from the east elevator is the north half.
  auto visit = [&](int k, bool ccw) {
    ride_to(k);
    const int half = at.at_east == ccw ? 0 : 1;
    const std::vector<SE2>& r = routes[half];
    Event e{Event::kVisit, at.tower, k, half, !ccw, 0, 0, static_cast<int>(r.size()) - 1};
    turn_to(&e, ccw ? r.front().theta() : r.back().theta() + std::numbers::pi);
    events.push_back(e);
    at.at_east = !at.at_east;
    at.ccw = ccw;
    at.heading = NormalizeAngle(ccw ? r.back().theta() : r.front().theta() + std::numbers::pi);
    return half;
  };
  auto transfer = [&](std::vector<Vector2> waypoints, int to) {
    std::vector<SE2> route =
        waypoints.empty() ? std::vector<SE2>{start} : SampleRoute(waypoints, o.step_length);
    Event e{Event::kTransfer,
            at.tower,
            0,
            static_cast<int>(transfers.size()),
            false,
            0,
            0,
            static_cast<int>(route.size()) - 1};
    turn_to(&e, route.front().theta());
    events.push_back(e);
    at.heading = NormalizeAngle(route.back().theta());
    at.tower = to;
    at.at_east = true;
    at.ccw = true;
    transfers.push_back(std::move(route));
  };
  const int top = o.stories - 1;
  for (int t = 0; t < o.towers; ++t) {
    std::vector<int> first_half(o.stories);
    for (int k = 0; k <= top; ++k) first_half[k] = visit(k, true);
    for (int k = (top - 1) / 10 * 10; top > 0 && k >= 0; k -= 10) visit(k, at.ccw);
    for (int k = 0; k <= top; ++k) visit(k, (first_half[k] == 1) == at.at_east);  // the other half
    if (top >= 1) {
      visit(1, at.ccw);
      visit(0, at.ccw);
    }
    const int to = t + 1 < o.towers ? t + 1 : 0;
    transfer(million_internal::TransferWaypoints(story, t, at.at_east, to), to);
  }
  total_poses = 1;
  for (const Event& e : events) total_poses += e.turn_steps + e.steps;
  upper_ids.resize(static_cast<size_t>(o.towers) * o.stories);
  ground_ids.assign(ground.landmarks().size(), -1);
  pose = start;
}

void MillionWorld::Impl::Observe(MillionStep* step) {
  const bool on_ground = story_index == 0;
  const Vector2 offset(on_ground ? 0.0 : tower * kTowerPitch, 0);
  const million_internal::Floor& floor = on_ground ? ground : upper;
  const double half_fov = options.sensor_fov_degrees * std::numbers::pi / 360;
  floor.Sense(SE2(pose.translation() - offset, pose.theta()), options.sensor_range, half_fov, &seen);
  std::vector<int>* ids = &ground_ids;
  if (!on_ground) {
    ids = &upper_ids[step->level];
    if (ids->empty()) ids->assign(floor.landmarks().size(), -1);
  }
  const double sigma_bearing = options.sigma_bearing_degrees * std::numbers::pi / 180;
  const Matrix2 rt = Rotation(pose.theta()).transpose();
  step->observations.clear();
  for (const int i : seen) {
    const Vector2 l = floor.landmarks()[i] + offset;
    int& id = (*ids)[i];
    if (id < 0) {
      id = static_cast<int>(true_landmarks.size());
      true_landmarks.push_back(l);
      landmark_levels.push_back(on_ground ? ground_owner[i] * options.stories : step->level);
    }
    // Range-bearing noise through the polar Jacobian J = R(b) diag(1, range): exact in Cartesian.
    const Vector2 rel = rt * (l - pose.translation());
    const double range = rel.norm(), bearing = std::atan2(rel.y(), rel.x());
    const double sigma_range = options.sigma_range_fraction * range;
    const Matrix2 r = Rotation(bearing);
    const double n_range = sensor_rng.Normal(sigma_range), n_bearing = sensor_rng.Normal(sigma_bearing);
    Observation obs;
    obs.pose = step->pose;
    obs.point = id;
    obs.measurement = rel + r * Vector2(n_range, range * n_bearing);
    obs.information =
        r * Vector2(1 / (sigma_range * sigma_range), 1 / std::pow(range * sigma_bearing, 2)).asDiagonal() *
        r.transpose();
    step->observations.push_back(obs);
  }
}

bool MillionWorld::Next(Step* step) {
  MillionStep full;
  if (!Next(&full)) return false;
  *step = std::move(static_cast<Step&>(full));
  return true;
}

bool MillionWorld::Next(MillionStep* step) {
  Impl& w = *impl_;
  if (w.finished) return false;
  step->elevator = false;
  step->waypoint = false;
  SE2 next = w.pose;
  bool ride = false;
  if (!w.started) {
    w.started = true;
    step->links.clear();
  } else {
    while (true) {
      if (w.event == static_cast<int>(w.events.size())) {
        w.finished = true;
        return false;
      }
      const Event& e = w.events[w.event];
      if (w.turn_done < e.turn_steps) {
        ++w.turn_done;
        ++w.stats.turn_steps;
        next = SE2(w.pose.translation(), w.pose.theta() + e.turn / e.turn_steps);
        break;
      }
      if (w.piece_done < e.steps) {
        auto route_pose = [&](int j) {
          if (e.kind == Event::kTransfer) return w.transfers[e.route][j];
          const std::vector<SE2>& r = w.routes[e.route];
          const SE2& p = e.reversed ? r[r.size() - 1 - j] : r[j];
          return SE2(p.translation() + Vector2(e.tower * kTowerPitch, 0),
                     p.theta() + (e.reversed ? std::numbers::pi : 0.0));
        };
        if (w.piece_done == 0 && e.kind != Event::kRide) {
          const double k = std::round((w.pose.theta() - route_pose(0).theta()) / (2 * std::numbers::pi));
          w.heading_shift = 2 * std::numbers::pi * k;
        }
        ++w.piece_done;
        if (e.kind == Event::kRide) {
          ride = true;
          w.story_index = e.story;
          ++w.stats.elevator_rides;
        } else {
          const SE2 p = route_pose(w.piece_done);
          next = SE2(p.translation(), p.theta() + w.heading_shift);
          if (w.piece_done == e.steps) {
            step->waypoint = true;
            if (e.kind == Event::kVisit) ++w.stats.story_visits;
          }
          w.tower =
              e.kind == Event::kTransfer ? million_internal::TowerAt(next.x(), w.options.towers) : e.tower;
          if (e.kind == Event::kTransfer) w.story_index = 0;
        }
        break;
      }
      ++w.event;
      w.turn_done = w.piece_done = 0;
    }
    // Odometry: Z = T v2t(e)^-1 with e ~ N(0, C), so that t2v(Z^-1 T) = e (building.h).
    const SE2 truth = Between(w.pose, next);
    Matrix3 cov;
    if (ride) {
      cov = Vector3(std::pow(w.options.elevator_sigma_xy, 2), std::pow(w.options.elevator_sigma_xy, 2),
                    std::pow(w.options.elevator_sigma_theta, 2))
                .asDiagonal();
    } else {
      cov = sim_internal::OdometryCovariance(truth, w.options.odometry_sigma, w.options.robot_radius);
    }
    const Vector3 e = cov.llt().matrixL() *
                      Vector3(w.odometry_rng.Normal(), w.odometry_rng.Normal(), w.odometry_rng.Normal());
    const Matrix3 information = cov.inverse();
    step->links.assign(1, PoseEdge{w.stats.poses - 1, w.stats.poses, truth * Inverse(SE2::FromVector(e)),
                                   0.5 * (information + information.transpose()), 0});
    w.stats.path_length += truth.translation().norm();
    w.pose = next;
  }
  step->elevator = ride;
  step->pose = w.stats.poses++;
  step->tower = w.tower;
  step->story = w.story_index;
  step->level = w.tower * w.options.stories + w.story_index;
  step->true_pose = SE2(w.pose.translation(), NormalizeAngle(w.pose.theta()));
  step->first_pose = step->true_pose;  // the start is known (the gauge); used on step 0 only
  w.Observe(step);
  const int count = static_cast<int>(step->observations.size());
  w.stats.observations += count;
  w.stats.max_observations_per_step = std::max(w.stats.max_observations_per_step, count);
  if (count == 0) ++w.stats.poses_without_observation;
  w.stats.landmarks = static_cast<int>(w.true_landmarks.size());
  return true;
}

}  // namespace loopbench
