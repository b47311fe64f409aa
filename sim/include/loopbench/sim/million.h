#pragma once

// The million-landmark loop of Frese & Schröder (IROS 2006; ../shared/docs/treemap.md §3b): towers of
// identical stories joined by elevators, the robot driving through them step by step. Mapping stays 2-D:
// every story of a tower lies on the same plane coordinates and is told apart only by its level.
//
// Story (procedural, standing in for the Bremen MZH level-3 floor plan; million_plan.cc): 85 m x 92 m, a
// 2 m corridor ring between an outer and an inner band of 136 rooms (about 4 m x 6 m, one door each),
// an elevator opening onto the ring's east and west legs, an entrance passage through the south band.
// Landmarks stand 0.15 m off the rooms' side walls (and a few corridor walls) every 0.5-0.7 m, spacing
// drawn from the seed: 2,617 per story, the same positions on every story and in every tower. The path
// follows the ring counter-clockwise and drives a rectangle 0.9 m inside every room it passes, rounded
// corners of 0.5 m, one step per step_length of arc: one loop is 8,448 steps, 2,306 m, 4.0 observations
// per step, and it sees 2,604 of the 2,617 landmarks (the original: 8,398 steps, 2,305 m, 3.9, 2,568 of
// 2,582). Towers stand every 100 m in x; on the ground floor (story 0) their passages open onto a corridor
// that joins them, so that the final return to the start closes the big loops. Corridor landmarks belong to
// the ground floor of the tower whose 100 m share of x holds them.
//
// Schedule (the original's 880 ELEVATETO transitions): per tower, up 0 -> 99, each story visit driving
// from one elevator to the other (half of the story's loop), counter-clockwise; down 99 -> 90 -> 80 ->
// ... -> 0, still counter-clockwise; up again 0 -> 99 driving the half of each story that the first
// climb did not (the robot turns on the spot once, at the start of this climb, and then drives
// clockwise); then 99 -> 1 -> 0; along the ground floor to the next tower; after the last tower back to
// the start (the east elevator of tower 0's ground floor, facing north). With fewer stories the down
// sweep visits the multiples of 10 below the top story and the final descent the stories 1 and 0 that
// exist. 212 visits per tower with 100 stories.
// An elevator ride is one step of pure vertical motion: zero planar motion, a new level. Its odometry is
// the identity measured with a fixed small covariance (elevator_sigma_xy, elevator_sigma_theta; the
// treemap.md §2 formula is singular for a zero step) and noise drawn from that covariance.
// Turning on the spot is one step per at most 45 degrees, with the §2 covariance of the pure rotation.
//
// Sensor and noise (run F): every landmark within sensor_range and +-sensor_fov/2 of the heading with a
// wall-free line of sight, range-bearing noise (sigma_bearing, sigma_range_fraction * range) turned into
// a Cartesian covariance through the polar Jacobian; odometry noise as BuildingOptions (treemap.md §2).
//
// Streamed: Next() produces one step at a time; no step's observations are kept once it is returned.
// Deterministic: same options, same steps, bit for bit.

#include <cstdint>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "loopbench/geometry/se2.h"

namespace loopbench {

struct MillionOptions {
  std::uint64_t seed = 2;  // the 100-story configs' ACTIVATENOISE 2
  int towers = 4;
  int stories = 100;  // per tower, including the ground floor (story 0)
  // Sensor (SENSOR 180 3 1, SENSORNOISE 1 deg, 1 %).
  double sensor_range = 3.0;
  double sensor_fov_degrees = 180;
  double sigma_bearing_degrees = 1.0;
  double sigma_range_fraction = 0.01;
  // Odometry (ODOMETRY 0 0.005 0.3).
  double odometry_sigma = 0.005;        // m / sqrt(m)
  double robot_radius = 0.3;            // m
  double elevator_sigma_xy = 0.001;     // m, odometry of an elevator ride
  double elevator_sigma_theta = 0.001;  // rad
  // Arc length per step (the original: one 0.25 m pixel per 8-connected step, 0.274 m on average).
  double step_length = 0.274;

  bool IsValid(std::string* error) const;
  nlohmann::json ToJson() const;
};

struct MillionObservation {
  int landmark = 0;                       // global id, in order of first sighting
  Vector2 measurement = Vector2::Zero();  // in the robot frame
  Matrix2 information = Matrix2::Identity();
};

struct MillionStep {
  int pose = 0;   // 0, 1, 2, ...
  int tower = 0;  // which tower the robot is in
  int story = 0;  // story within the tower
  int level = 0;  // tower * stories + story: the level for selective estimates
  SE2 true_pose;
  // From pose - 1 to pose, g2o convention (z ~ X_{pose-1}^-1 X_pose); identity on step 0.
  SE2 odometry;
  Matrix3 odometry_information = Matrix3::Identity();
  std::vector<MillionObservation> observations;  // from `pose`
  bool elevator = false;  // this step rode an elevator (level changed, no planar motion)
  bool waypoint = false;  // end of a story visit or of the ground-floor transfer: a snapshot point
};

struct MillionStats {
  int landmarks = 0;              // n: landmarks observed so far
  std::int64_t observations = 0;  // m (treemap counts scalar rows: 2 m)
  int poses = 0;                  // p
  int elevator_rides = 0;
  int story_visits = 0;
  double path_length = 0;  // m, planar
  int turn_steps = 0;      // steps turning on the spot
  int max_observations_per_step = 0;
  int poses_without_observation = 0;

  nlohmann::json ToJson() const;
};

class MillionWorld {
 public:
  // Throws std::invalid_argument when !options.IsValid().
  explicit MillionWorld(const MillionOptions& options);
  ~MillionWorld();
  MillionWorld(MillionWorld&&) noexcept;
  MillionWorld& operator=(MillionWorld&&) noexcept;

  // The next step, or false when the tour is over.
  bool Next(MillionStep* step);

  const MillionStats& stats() const;
  // How many steps Next() will return in all (known in advance: the path does not depend on the noise).
  int total_poses() const;
  // Landmarks per story (stories >= 1; the ground floor has the corridor's besides).
  int landmarks_per_story() const;
  // Ground truth of a landmark seen so far (by global id), and its level.
  Vector2 TrueLandmark(int id) const;
  int LandmarkLevel(int id) const;
  // {"walls": [[x1, y1, x2, y2], ...], ...} of one tower's story (plots/floor_plan.h), in plane
  // coordinates.
  nlohmann::json FloorPlanJson(int tower, int story) const;
  // Every landmark of one tower's story (seen or not), in plane coordinates, in the story's own order.
  std::vector<Vector2> StoryLandmarks(int tower, int story) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The original run's numbers (treemap.md §3b), for reports.
nlohmann::json FreseMillionReferenceStats();

}  // namespace loopbench
