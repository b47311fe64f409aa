// The synthetic DLR-like building world (building.h): the robot's path through the plan, the floor
// markers, the camera and the noisy measurements.

#include "loopbench/sim/building.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>
#include <stdexcept>
#include <utility>

#include "loopbench/geometry/angles.h"
#include "loopbench/model/invalid.h"
#include "loopbench/model/problem2d_builder.h"
#include "loopbench/report/json_fields.h"
#include "loopbench/sim/random.h"
#include "sim_common.h"

namespace loopbench {
namespace {

using sim_internal::Cross;
using sim_internal::OdometryCovariance;
using sim_internal::RoundCorners;
using sim_internal::SamplePath;

// The waypoints: the corridor tour with a visit of every room on the first pass along its corridor
// (corridors_first: after the corridor tour alone).
std::vector<Vector2> Waypoints(const BuildingPlan& plan, const BuildingOptions& o, int* rooms_visited) {
  std::vector<Vector2> w{plan.tour.front()};
  if (o.corridors_first) w.insert(w.end(), plan.tour.begin() + 1, plan.tour.end());
  std::vector<bool> visited(plan.rooms.size(), false);
  for (size_t e = 0; e + 1 < plan.tour.size(); ++e) {
    const Vector2 a = plan.tour[e], b = plan.tour[e + 1];
    const double length = (b - a).norm();
    const Vector2 u = (b - a) / length;
    std::vector<std::pair<double, int>> on_edge;
    for (size_t r = 0; r < plan.rooms.size(); ++r) {
      if (visited[r]) continue;
      const Vector2 c = plan.rooms[r].door - plan.rooms[r].inward * (plan.corridor_width / 2);
      const double s = (c - a).dot(u);
      if (std::abs(Cross(u, c - a)) < 1e-6 && s > 1e-6 && s < length - 1e-6) on_edge.push_back({s, r});
    }
    std::sort(on_edge.begin(), on_edge.end());
    for (const auto& [s, r] : on_edge) {
      visited[r] = true;
      const BuildingRoom& room = plan.rooms[r];
      const Vector2 c = room.door - room.inward * (plan.corridor_width / 2);
      const Vector2 in = room.door + room.inward * o.room_penetration;
      const Vector2 q1 = in + room.inward * o.room_loop_side;
      w.insert(w.end(), {c, q1, q1 + u * o.room_loop_side, in + u * o.room_loop_side, in, c});
    }
    w.push_back(b);
  }
  *rooms_visited = static_cast<int>(std::count(visited.begin(), visited.end(), true));
  return w;
}

// Markers on a jittered grid over every floor rectangle.
std::vector<Vector2> PlaceMarkers(const BuildingPlan& plan, const BuildingOptions& o, Random& rng) {
  std::vector<Vector2> markers;
  for (const BuildingRect& f : plan.floors) {
    const Vector2 lo = f.min + Vector2::Constant(o.landmark_margin);
    const Vector2 hi = f.max - Vector2::Constant(o.landmark_margin);
    const Vector2 span = hi - lo;
    const int nx = static_cast<int>(std::lround(span.x() / o.landmark_spacing)) + 1;
    const int ny = static_cast<int>(std::lround(span.y() / o.landmark_spacing)) + 1;
    for (int iy = 0; iy < ny; ++iy) {
      for (int ix = 0; ix < nx; ++ix) {
        const double fx = nx == 1 ? 0.5 : static_cast<double>(ix) / (nx - 1);
        const double fy = ny == 1 ? 0.5 : static_cast<double>(iy) / (ny - 1);
        const double jx = (2 * rng.Uniform() - 1) * o.landmark_jitter;
        const double jy = (2 * rng.Uniform() - 1) * o.landmark_jitter;
        markers.emplace_back(std::clamp(lo.x() + fx * span.x() + jx, lo.x(), hi.x()),
                             std::clamp(lo.y() + fy * span.y() + jy, lo.y(), hi.y()));
      }
    }
  }
  return markers;
}

}  // namespace

bool BuildingOptions::IsValid(std::string* error) const {
  using sim_internal::Positive;
  if (!(Positive(step_length) && step_length <= 1.0))
    return Invalid(error, "step_length must be in (0, 1] m");
  if (!(room_penetration >= 0 && room_loop_side > 0 && room_penetration + room_loop_side <= 4.5))
    return Invalid(error, "room_penetration + room_loop_side must fit in a room (<= 4.5 m), side > 0");
  if (!(room_loop_side <= 2.5)) return Invalid(error, "room_loop_side must be at most 2.5 m");
  if (!(corner_radius >= 0 && corner_radius <= 1.0))
    return Invalid(error, "corner_radius must be in [0, 1] m");
  if (!(laps >= 1 && laps <= 20)) return Invalid(error, "laps must be in [1, 20]");
  if (!(landmark_spacing >= 0.3 && landmark_spacing <= 10))
    return Invalid(error, "landmark_spacing must be in [0.3, 10] m");
  if (!(landmark_jitter >= 0 && landmark_jitter <= landmark_spacing / 2))
    return Invalid(error, "landmark_jitter must be in [0, landmark_spacing / 2]");
  if (!(landmark_margin >= 0 && landmark_margin < 0.9))
    return Invalid(error, "landmark_margin must be in [0, 0.9) m");
  if (min_observations < 1) return Invalid(error, "min_observations must be at least 1");
  if (!(Positive(sigma_along) && Positive(sigma_across)))
    return Invalid(error, "observation sigmas must be positive");
  return sim_internal::ValidSensorAndRobot(sensor_range, 50, sensor_fov_degrees, odometry_sigma, robot_radius,
                                           error);
}

LOOPBENCH_JSON_FIELDS(BuildingOptions, seed, step_length, corridors_first, room_penetration, room_loop_side,
                      corner_radius, laps, landmark_spacing, landmark_jitter, landmark_margin,
                      min_observations, sensor_range, sensor_fov_degrees, sigma_along, sigma_across,
                      odometry_sigma, robot_radius)

nlohmann::json BuildingOptions::ToJson() const { return *this; }

nlohmann::json BuildingStats::ToJson() const {
  return {{"n", landmarks},
          {"m", measurement_rows},
          {"p", steps},
          {"observations", observations},
          {"poses", poses},
          {"rooms", rooms},
          {"rooms_visited", rooms_visited},
          {"path_length", path_length},
          {"mean_observations_per_pose", mean_observations_per_step},
          {"max_observations_per_pose", max_observations_per_step},
          {"poses_without_observation", steps_without_observation},
          {"largest_landmark_degree", largest_landmark_degree},
          {"markers_placed", markers_placed},
          {"max_observation_range", max_observation_range},
          {"total_turn", total_turn}};
}

nlohmann::json DlrReferenceStats() {
  return {{"source", "DLR Spatial Cognition data set, docs/treemap.md §3a"},
          {"size", "60 m x 45 m (true path 58.5 m x 42.1 m)"},
          {"rooms", 29},
          {"n", 725},
          {"m", 29142},
          {"p", 3297},
          {"path_length", 505.006},
          {"large_loops", 3},
          {"public_copy",
           {{"observations", 14237},
            {"landmarks", 560},
            {"mean_observations_per_step", 4.3},
            {"max_observations_per_step", 13},
            {"steps_without_observation", 118},
            {"median_observations_per_landmark", 20},
            {"max_observations_per_landmark", 93},
            {"max_range", 4.36},
            {"total_turn", 42.1}}},
          {"sigma", "about 4 cm x 5-7 cm"}};
}

BuildingWorld GenerateBuilding(const BuildingOptions& o) {
  if (std::string why; !o.IsValid(&why)) throw std::invalid_argument("BuildingOptions: " + why);
  Random marker_rng = Random::Stream(o.seed, 1), odometry_rng = Random::Stream(o.seed, 2),
         sensor_rng = Random::Stream(o.seed, 3);
  BuildingWorld world;
  world.plan = MakeBuildingPlan();
  const BuildingPlan& plan = world.plan;
  BuildingStats& st = world.stats;
  st.rooms = static_cast<int>(plan.rooms.size());

  // The true path (headings unwrapped here, wrapped when stored).
  std::vector<SE2> path =
      SamplePath(RoundCorners(Waypoints(plan, o, &st.rooms_visited), o.corner_radius), o.step_length);
  const size_t lap_poses = path.size();
  const SE2 lap_motion = path.back() * Inverse(path.front());
  SE2 shift = lap_motion;
  for (int lap = 1; lap < o.laps; ++lap, shift = lap_motion * shift) {
    for (size_t j = 1; j < lap_poses; ++j) path.push_back(shift * path[j]);
  }
  const int num_poses = static_cast<int>(path.size());

  // What each pose sees, without noise; markers on a grid of cells of the sensor range.
  const std::vector<Vector2> markers = PlaceMarkers(plan, o, marker_rng);
  st.markers_placed = static_cast<int>(markers.size());
  const double cell = o.sensor_range;
  const int cols = static_cast<int>(std::ceil(plan.width / cell)) + 1;
  const int rows = static_cast<int>(std::ceil(plan.height / cell)) + 1;
  std::vector<std::vector<int>> grid(static_cast<size_t>(cols) * rows);
  auto cell_of = [&](const Vector2& p, int* cx, int* cy) {
    *cx = std::clamp(static_cast<int>(std::floor(p.x() / cell)), 0, cols - 1);
    *cy = std::clamp(static_cast<int>(std::floor(p.y() / cell)), 0, rows - 1);
  };
  for (int i = 0; i < static_cast<int>(markers.size()); ++i) {
    int cx, cy;
    cell_of(markers[i], &cx, &cy);
    grid[static_cast<size_t>(cy) * cols + cx].push_back(i);
  }
  const double half_fov = o.sensor_fov_degrees * std::numbers::pi / 360.0;
  std::vector<std::vector<int>> seen(num_poses);
  std::vector<int> count(markers.size(), 0);
  for (int k = 0; k < num_poses; ++k) {
    int cx, cy;
    cell_of(path[k].translation(), &cx, &cy);
    for (int y = std::max(0, cy - 1); y <= std::min(rows - 1, cy + 1); ++y) {
      for (int x = std::max(0, cx - 1); x <= std::min(cols - 1, cx + 1); ++x) {
        for (int i : grid[static_cast<size_t>(y) * cols + x]) {
          const Vector2 rel = InverseTransformPoint(path[k], markers[i]);
          const double range = rel.norm();
          if (range > o.sensor_range || range < 1e-6) continue;
          if (std::abs(std::atan2(rel.y(), rel.x())) > half_fov) continue;
          if (Occluded(plan, path[k].translation(), markers[i])) continue;
          seen[k].push_back(i);
        }
      }
    }
    std::sort(seen[k].begin(), seen[k].end());
    for (int i : seen[k]) ++count[i];
  }

  // Measurements and the problem.
  Problem2DBuilder builder("building seed " + std::to_string(o.seed));
  std::vector<SE2> dead_reckoning{path[0]};
  for (int k = 1; k < num_poses; ++k) {
    const SE2 step = Between(path[k - 1], path[k]);
    const Matrix3 cov = OdometryCovariance(step, o.odometry_sigma, o.robot_radius);
    const Vector3 e =
        cov.llt().matrixL() * Vector3(odometry_rng.Normal(), odometry_rng.Normal(), odometry_rng.Normal());
    const SE2 z = step * Inverse(SE2::FromVector(e));
    Matrix3 information = cov.inverse();
    information = (0.5 * (information + information.transpose())).eval();
    builder.AddEdge(k - 1, k, z, information, 0);
    dead_reckoning.push_back(dead_reckoning.back() * z);
    st.path_length += step.translation().norm();
  }
  for (int k = 0; k < num_poses; ++k) {
    builder.AddPose(k, SE2(dead_reckoning[k].translation(), NormalizeAngle(dead_reckoning[k].theta())), 0);
  }
  std::vector<VertexId> id_of(markers.size(), -1);
  std::vector<int> degree;
  for (int k = 0; k < num_poses; ++k) {
    int kept = 0;
    for (int i : seen[k]) {
      if (count[i] < o.min_observations) continue;
      const Vector2 truth = InverseTransformPoint(path[k], markers[i]);
      const Matrix2 r = Rotation(std::atan2(truth.y(), truth.x()));
      const Vector2 z =
          truth + r * Vector2(sensor_rng.Normal(o.sigma_along), sensor_rng.Normal(o.sigma_across));
      const Matrix2 information =
          r *
          Vector2(1 / (o.sigma_along * o.sigma_along), 1 / (o.sigma_across * o.sigma_across)).asDiagonal() *
          r.transpose();
      if (id_of[i] < 0) {
        id_of[i] = num_poses + static_cast<VertexId>(world.true_landmarks.size());
        world.true_landmarks.push_back(markers[i]);
        degree.push_back(0);
        builder.AddPoint(id_of[i], TransformPoint(dead_reckoning[k], z), 0);
      }
      builder.AddObservation(k, id_of[i], z, information, 0);
      ++degree[id_of[i] - num_poses];
      st.max_observation_range = std::max(st.max_observation_range, truth.norm());
      ++kept;
    }
    st.observations += kept;
    st.max_observations_per_step = std::max(st.max_observations_per_step, kept);
    if (kept == 0) ++st.steps_without_observation;
  }
  world.problem = std::move(builder).Build();  // validates: finite, SPD, connected
  world.true_poses.reserve(num_poses);
  for (const SE2& x : path) world.true_poses.emplace_back(x.translation(), NormalizeAngle(x.theta()));

  st.poses = num_poses;
  st.steps = num_poses - 1;
  st.landmarks = static_cast<int>(world.true_landmarks.size());
  st.measurement_rows = 2 * st.observations;
  st.mean_observations_per_step = static_cast<double>(st.observations) / num_poses;
  st.largest_landmark_degree = degree.empty() ? 0 : *std::max_element(degree.begin(), degree.end());
  st.total_turn = path.back().theta() - path.front().theta();
  return world;
}

}  // namespace loopbench
