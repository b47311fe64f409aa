#pragma once

// A synthetic 29-room office building standing in for the DLR "Spatial Cognition" data set of Frese's
// treemap (docs/treemap.md §3a): a fixed 60 m x 45 m plan (building_plan.cc), a closed corridor tour that
// closes three large loops and enters every room, floor markers seen by a camera with wall occlusion, and
// the original simulator's odometry noise (docs/treemap.md §2).
// Plan, path, sensor, odometry and the seed-1 numbers: docs/worlds.md §building; the exact geometry,
// noise application, id order and random streams: docs/worlds.md §building: generator details.
// Deterministic: same options, same bytes.

#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "loopbench/geometry/segment.h"
#include "loopbench/model/problem2d.h"

namespace loopbench {

struct BuildingOptions {
  std::uint64_t seed = 1;
  // Path.
  double step_length = 0.1535;    // m of arc length between poses
  double room_penetration = 2.0;  // m past the door before the square
  double room_loop_side = 1.0;    // m, side of the square driven in each room
  double corner_radius = 0.4;     // m, rounding of the path's corners
  int laps = 1;                   // times the tour is driven (1 to 20)
  // Drive the corridor tour once without the rooms before the tour that visits them: the large loops then
  // close early and the rooms add landmarks to a map whose loops are closed.
  bool corridors_first = false;
  // Floor markers.
  double landmark_spacing = 1.6;  // m, grid spacing
  double landmark_jitter = 0.25;  // m, uniform +- jitter on each coordinate
  double landmark_margin = 0.3;   // m, distance kept from walls
  int min_observations = 2;       // markers seen fewer times are dropped
  // Sensor.
  double sensor_range = 4.0;       // m
  double sensor_fov_degrees = 90;  // full opening angle, centred on the heading
  double sigma_along = 0.06;       // m, along the line of sight
  double sigma_across = 0.04;      // m, across it
  // Odometry (docs/treemap.md §2).
  double odometry_sigma = 0.01;  // m / sqrt(m)
  double robot_radius = 0.3;     // m

  bool IsValid(std::string* error) const;
  nlohmann::json ToJson() const;
};

struct BuildingRect {
  Vector2 min = Vector2::Zero();
  Vector2 max = Vector2::Zero();
};

struct BuildingRoom {
  BuildingRect bounds;
  Vector2 door = Vector2::Zero();    // centre of the door gap, on the wall
  Vector2 inward = Vector2::Zero();  // unit normal from the corridor into the room
};

struct BuildingPlan {
  double width = 0, height = 0;
  std::vector<Segment> walls;  // door gaps cut out
  std::vector<Segment> doors;  // the gaps
  std::vector<BuildingRoom> rooms;
  std::vector<BuildingRect> floors;  // non-overlapping: every room and corridor piece
  std::vector<Vector2> tour;         // corridor graph nodes in driving order (closed: last = first)
  double corridor_width = 0;
};

// The fixed plan (docs/worlds.md §building: generator details).
BuildingPlan MakeBuildingPlan();

// True when the open segment p-q crosses or touches a wall.
bool Occluded(const BuildingPlan& plan, const Vector2& p, const Vector2& q);

// {"walls": [[x1, y1, x2, y2], ...], "doors": [...]} (plots/floor_plan.h).
nlohmann::json FloorPlanJson(const BuildingPlan& plan);

struct BuildingStats {
  int landmarks = 0;         // n
  int observations = 0;      // landmark observations
  int measurement_rows = 0;  // m = 2 * observations (scalar rows, as treemap counts them)
  int steps = 0;             // p = poses - 1
  int poses = 0;
  int rooms = 0;
  int rooms_visited = 0;
  double path_length = 0;  // m, sum of |(dx, dy)| over the true steps
  double mean_observations_per_step = 0;
  int max_observations_per_step = 0;
  int steps_without_observation = 0;
  int largest_landmark_degree = 0;  // most observations of one marker
  int markers_placed = 0;           // before dropping the rarely seen ones
  double max_observation_range = 0;
  double total_turn = 0;  // rad, summed signed heading change

  nlohmann::json ToJson() const;
};

// Pose ids 0..P-1, marker ids P.. in order of first sighting; odometry edges, then observations in pose
// order. Headings are wrapped to [-pi, pi) in true_poses and the estimates (unwrapped in the odometry).
struct BuildingWorld {
  Problem2D problem;                    // dead reckoning, markers from their first observation
  std::vector<SE2> true_poses;          // by pose index
  std::vector<Vector2> true_landmarks;  // by point index
  BuildingPlan plan;
  BuildingStats stats;
};

// Throws std::invalid_argument when !options.IsValid().
BuildingWorld GenerateBuilding(const BuildingOptions& options);

// The DLR numbers quoted in docs/treemap.md §3a, for world.json.
nlohmann::json DlrReferenceStats();

}  // namespace loopbench
