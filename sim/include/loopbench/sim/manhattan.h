#pragma once

// Olson's synthetic "Manhattan world" (the M3500 data set of Olson, Leonard, Teller, ICRA 2006), rebuilt
// from the statistics of the public file and its true path (docs/sgd.md §2.1): a 1 m step walk on a street
// grid that turns only at intersections, Poisson recognition attempts for the loop closures, Gaussian noise
// on every relative pose (optionally extra rotation noise, the M3500a/b/c recipe).
// Parameters and what they reproduce: docs/worlds.md §manhattan; the closure model's formula, edge order,
// noise and random streams: docs/worlds.md §manhattan: generator details.
// Deterministic: same options, same bytes. O(N): a million poses take about 3 s, and 0.5 GB as a Problem2D
// (GenerateManhattan) or about 90 MB streamed into SGD's store (GenerateManhattanSgdStore).

#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <utility>
#include <vector>

#include "loopbench/model/problem2d.h"
#include "loopbench/sgd/constraint_store.h"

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
  // Loop closures (the model: docs/worlds.md §manhattan: generator details).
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

// Receives a world as StreamManhattan generates it: Begin once with the counts, then Pose(0) and, for
// k = 1 .. N-1, Pose(k) followed by the odometry edge k-1 -> k, then the loop closures in order (so an
// edge never names a pose not yet given). Indices are
// pose indices (= ids); `estimate` is dead reckoning.
class ManhattanSink {
 public:
  virtual ~ManhattanSink() = default;
  virtual void Begin(int poses, std::int64_t edges) = 0;
  virtual void Pose(int index, const SE2& estimate, const SE2& truth) = 0;
  virtual void Edge(int from, int to, const SE2& measurement, const Matrix3& information) = 0;
};

// The generator: the world into `sink`, without keeping it (the walk and the closures, 12 bytes a pose and
// 8 a closure, are all it holds while the sink fills; the closure search's hash is freed before). Throws
// std::invalid_argument when !options.IsValid().
ManhattanStats StreamManhattan(const ManhattanOptions& options, ManhattanSink* sink);

// StreamManhattan into a Problem2D and the true poses. Throws std::invalid_argument when !options.IsValid().
ManhattanWorld GenerateManhattan(const ManhattanOptions& options);

// StreamManhattan straight into SGD's store (sgd/constraint_store.h), for worlds too large to hold as a
// Problem2D: the same poses and constraints, bit for bit, as SgdConstraintStore::FromProblem of
// GenerateManhattan's problem.
SgdConstraintStore GenerateManhattanSgdStore(const ManhattanOptions& options,
                                             ManhattanStats* stats = nullptr);

// The statistics of the public M3500 (manhattanOlson3500.g2o and its true path) as quoted in
// docs/sgd.md §2.1, plus the intersection choices counted on its true path; for reports that put a
// generated world next to the original.
nlohmann::json M3500ReferenceStats();

}  // namespace loopbench
