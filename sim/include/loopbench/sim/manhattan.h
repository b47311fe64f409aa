#pragma once

// Olson's synthetic "Manhattan world" (the M3500 data set of Olson, Leonard, Teller, ICRA 2006), rebuilt from
// the statistics of the public file (docs/sgd.md §2.1) and of its true path. The noisy odometry of
// manhattanOlson3500.g2o rounds to one of four exact moves, so it gives the true path back exactly, and that
// path shows a street grid: blocks of 4 m, the robot drives along the streets and chooses only at the
// intersections (straight 45, left 273, right 276, U-turn 280 of 874 choices). Per step that is
// P(straight) = 0.75 + 0.25 * 0.05 = 0.76 and 0.08 for each turn, the frequencies docs/sgd.md quotes.
//
// Walk: 1 m steps on a grid; pose 0 at the origin facing +x, 1 m past an intersection (as in M3500, whose
// first turn is at pose 3). Intersections are the cells with (x + 1) mod block == 0 and y mod block == 0
// (in grid steps); block = 1 makes every cell one, so turns may happen anywhere. The walk is not confined:
// M3500's 89 m x 57 m is one draw of this kind of walk (the mean span over seeds is about 95 m x 95 m).
//
// Loop closures. Independent per-pair detection does not fit M3500: a pose with one older pose on its cell
// closes with it 27 % of the time, a pose with twelve or more such poses closes with each only 4 % of the
// time, so the number of closures per pose saturates. The model here (the constants are fitted to M3500's
// true path, see manhattan.cc): pose k makes A ~ Poisson(closure_attempts) recognition attempts; each
// attempt matches one older pose j (k - j >= closure_min_separation, true distance d <= max_closure_distance)
// with probability w(d_kj) / (closure_miss_weight + sum_i w(d_ki)), and nothing otherwise, with
//   w(d) = 1 / (1 + (d / closure_falloff_distance)^closure_falloff_power).
// Attempts may pick the same pose twice: such duplicate pairs are kept, as in M3500 (145 there).
//
// Edges: the odometry chain first (k-1 -> k), then the closures ordered by the newer pose. As in every public
// M3500 file (manhattanOlson3500.g2o and .txt, input_M3500_g2o.g2o, manhattan.g2o: all 6007 + 2099 closure
// records), a closure is stored from the older pose to the newer one (lower id first, measurement = pose of
// the newer in the frame of the older); newer_first = true flips that (higher id first).
//
// Noise: every measured relative pose is the true one plus independent Gaussian noise of noise_sigma on x, y
// and theta (M3500: sigma^2 = 0.0005, information 2000 I). extra_rotation_sigma adds independent Gaussian
// noise of that sigma on every relative rotation (the M3500a/b/c recipe: 0.1, 0.2, 0.3 rad), and the theta
// information is then set consistently to 1 / (noise_sigma^2 + extra_rotation_sigma^2), so chi2 at the truth
// stays a chi-square with 3 * edges degrees of freedom. The pose estimates are dead reckoning from the noisy
// odometry (theta wrapped to [-pi, pi), as in the public file).
//
// Determinism: the walk, the closures, the base noise and the extra rotation noise come from four separate
// loopbench::Random streams derived from the seed, so the a/b/c variants share the graph and the base noise
// of the plain world. Same options, same bytes.
//
// Cost: O(N) with a spatial hash of the visited cells (an attempt costs O(cells in range), not O(poses in
// range)): 1,000,000 poses take about 3 s and 0.5 GB.

#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <utility>
#include <vector>

#include "loopbench/model/problem2d.h"

namespace loopbench {

struct ManhattanOptions {
  int poses = 3500;        // number of poses (>= 2)
  std::uint64_t seed = 1;  // random seed
  double grid_step = 1.0;  // m per step
  int block = 4;           // steps between intersections (1: a choice at every step)
  // Choice at an intersection (U-turn: the rest, 1 - straight - left - right).
  double straight_probability = 0.05;
  double left_probability = 0.3167;
  double right_probability = 0.3167;
  // Loop closures (see the model above).
  int closure_min_separation = 4;                  // steps
  double max_closure_distance = 4.47213595499958;  // m (sqrt(20): M3500's largest)
  double closure_attempts = 1.2;                   // mean recognition attempts per pose
  double closure_miss_weight = 2.0;                // weight of "recognise nothing"
  double closure_falloff_distance = 0.9;           // m, where w(d) = 1/2
  double closure_falloff_power = 4.0;              // steepness of w(d)
  bool newer_first = false;                        // store closures as newer -> older
  // Noise (1-sigma) on x (m), y (m) and theta (rad) of every measurement: sqrt(0.0005).
  double noise_sigma = 0.022360679774997897;
  double extra_rotation_sigma = 0.0;  // rad, extra noise on every relative rotation (M3500a/b/c)

  bool IsValid(std::string* error) const;
  nlohmann::json ToJson() const;
};

struct ManhattanStats {
  int poses = 0;
  int odometry_edges = 0;
  int loop_closures = 0;
  int duplicate_closures = 0;  // closure edges whose pose pair an earlier closure already has
  int repeated_pairs = 0;      // distinct pose pairs closed more than once
  // (squared true distance in grid steps, closures) for every distance that occurs on the grid within range:
  // (0, n), (1, n), (2, n), (4, n), (5, n), (8, n), ... are the counts at 0, 1, 1.41, 2, 2.24, 2.83 steps.
  std::vector<std::pair<int, int>> closures_by_squared_distance;
  // closures_per_pose[c] = number of poses that emit c closures.
  std::vector<int> closures_per_pose;
  int min_separation = 0, median_separation = 0, max_separation = 0;  // k - j over the closures
  // Steps by the turn taken before moving (of the previous heading): straight, left, right, U-turn.
  int straight = 0, left = 0, right = 0, u_turn = 0;
  double x_min = 0, x_max = 0, y_min = 0, y_max = 0;  // true path, m
  int distinct_cells = 0;
  int busiest_cell_visits = 0;

  nlohmann::json ToJson() const;
};

struct ManhattanWorld {
  Problem2D problem;            // measurements; poses initialised by dead reckoning
  std::vector<SE2> true_poses;  // by pose index (= id)
  ManhattanStats stats;
};

// Throws std::invalid_argument when !options.IsValid().
ManhattanWorld GenerateManhattan(const ManhattanOptions& options);

// The statistics of the public M3500 (manhattanOlson3500.g2o and its true path) as quoted in
// docs/sgd.md §2.1, plus the intersection choices counted on its true path; for reports that put a
// generated world next to the original.
nlohmann::json M3500ReferenceStats();

}  // namespace loopbench
