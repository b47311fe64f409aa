#pragma once

// A synthetic office building standing in for the DLR "Spatial Cognition" data set of Frese's treemap
// (docs/treemap.md §3a: about 60 m x 45 m, 29 rooms, 505 m in about 3300 steps, 3 large loops, a
// camera seeing circular floor markers with sigma about 4-7 cm and at most about 4.4 m away).
//
// Plan (fixed, 60 m x 45 m, building_plan.cc): a 2 m wide corridor ring (centre lines x = 7, x = 53,
// y = 7, y = 38) with two 2 m cross corridors (x = 22 and x = 38). Outside the ring, bands of 6 m deep
// rooms: 8 along the bottom, 8 along the top, 5 on the left, 5 on the right (26); the three blocks inside
// the ring each hold one room whose door opens on a cross corridor (3): 29 rooms, each with one 1 m door
// gap in the middle of its corridor wall. The corner squares and the rest of the inner blocks are closed.
//
// Path: a closed tour of the corridor graph starting at the bottom end of the left cross corridor, heading
// west: the whole ring (the first loop closes when the robot is back at the start), up the left cross
// corridor (second loop), east along the top middle, down the right cross corridor (third loop) and west
// back to the start. On the first pass along a corridor the robot visits every room whose door opens on
// it: it turns in through the door, drives room_penetration + room_loop_side into the room, drives a
// square of side room_loop_side (turning towards its travel direction), comes back out through the door
// and goes on. Corners are rounded with arcs of corner_radius (less where segments are short). Poses are
// sampled every step_length metres of arc length; the heading is the path's tangent, unwrapped for the
// odometry and wrapped to [-pi, pi) in true_poses and the dead-reckoned estimates. With laps > 1 the robot
// drives the same tour (rooms included) again: lap l repeats lap 0's poses after l times the rigid motion
// from the tour's first pose to its last (the tour is closed, so that motion is a few centimetres and a
// whole number of turns). The map is complete after the first lap; later laps only add poses and
// observations, which is how one sees what the step cost does when n stops growing and p does not. With
// corridors_first the robot first drives the tour without entering any room (all three loops close), then
// the tour above: the rooms then add landmarks to a map whose loops are already closed.
//
// Sensor: the floor markers (circular fiducials) within sensor_range and +-sensor_fov/2 of the heading
// whose line of sight crosses no wall (doors are gaps). Each observation is the marker's true position in
// the robot frame (x forward, y left) plus Gaussian noise of sigma_along along the line of sight and
// sigma_across across it, so its 2 x 2 covariance R(b) diag(sigma_along^2, sigma_across^2) R(b)^T (b: the
// true bearing) is full in the robot frame; the information is its exact inverse. Markers lie on a jittered
// grid of landmark_spacing over every room and corridor floor; markers seen fewer than min_observations
// times are dropped, so every remaining one is constrained.
//
// Odometry (docs/treemap.md §2, the TmgSimulator formula): for a true step (dx, dy, dtheta) in the old pose's
// frame, d = |(dx, dy, robot_radius * dtheta)|, sigma_t^2 = odometry_sigma^2 d, sigma_theta^2 =
// odometry_sigma^2 d / robot_radius^2 and
//   C = [[st dy^2 / 3 + sigma_t^2, -st dx dy / 3, -st dy / 2],
//        [-st dx dy / 3, st dx^2 / 3 + sigma_t^2, st dx / 2],
//        [-st dy / 2, st dx / 2, st]],  st = sigma_theta^2.
// The measurement is Z = T * v2t(e)^-1 with e ~ N(0, C) (T the true step), so that the g2o error
// t2v(Z^-1 T) = e and chi2 at the truth is exactly chi-square; the information is C^-1. No bias.
//
// Problem: VERTEX_SE2 per pose (dead reckoning from the noisy odometry, from the true start pose), then
// VERTEX_XY per marker (from its first noisy observation and the dead-reckoned pose), EDGE_SE2 odometry,
// EDGE_SE2_XY observations in pose order. Pose ids 0..P-1, marker ids P.. in order of first sighting.
// Determinism: three loopbench::Random streams (markers, odometry noise, observation noise) derived from
// the seed; same options, same bytes.

#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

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

struct BuildingSegment {
  Vector2 a = Vector2::Zero();
  Vector2 b = Vector2::Zero();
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
  std::vector<BuildingSegment> walls;  // door gaps cut out
  std::vector<BuildingSegment> doors;  // the gaps
  std::vector<BuildingRoom> rooms;
  std::vector<BuildingRect> floors;  // non-overlapping: every room and corridor piece
  std::vector<Vector2> tour;         // corridor graph nodes in driving order (closed: last = first)
  double corridor_width = 0;
};

// The fixed plan described above.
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
