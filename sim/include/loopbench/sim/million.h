#pragma once

// The million-landmark loop of Frese & Schröder (IROS 2006; docs/treemap.md §3b): towers of identical
// stories joined by elevators, the robot driving through them step by step. Mapping stays 2-D: every story
// of a tower lies on the same plane coordinates and is told apart only by its level.
// Story plan, schedule, elevator rides and run F's noise: docs/worlds.md §million and §million: generator
// details (the story template is million_plan.cc).
// Streamed: Next() produces one step at a time; no step's observations are kept once it is returned.
// Deterministic: same options, same steps, bit for bit.

#include <cstdint>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "loopbench/geometry/se2.h"
#include "loopbench/model/step.h"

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

// One step of the tour (model/step.h: pose, level, the odometry link from pose - 1, the observations, landmark
// ids in order of first sighting) and what only a simulation knows.
struct MillionStep : Step {
  int tower = 0;  // which tower the robot is in
  int story = 0;  // story within the tower; level = tower * stories + story
  SE2 true_pose;
  bool elevator = false;  // this step rode an elevator (level changed, no planar motion)
  bool waypoint = false;  // end of a story visit or of the ground-floor transfer: a snapshot point

  // The odometry from pose - 1 (g2o convention); the identity with unit information on step 0.
  SE2 odometry() const { return links.empty() ? SE2() : links.front().measurement; }
  Matrix3 odometry_information() const {
    return links.empty() ? Matrix3::Identity() : links.front().information;
  }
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

class MillionWorld : public StepSource {
 public:
  // Throws std::invalid_argument when !options.IsValid().
  explicit MillionWorld(const MillionOptions& options);
  ~MillionWorld() override;
  MillionWorld(MillionWorld&&) noexcept;
  MillionWorld& operator=(MillionWorld&&) noexcept;

  // The next step, or false when the tour is over.
  bool Next(MillionStep* step);
  bool Next(Step* step) override;  // the same, without the simulation's extras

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

// The original run's numbers (docs/treemap.md §3b), for reports.
nlohmann::json FreseMillionReferenceStats();

}  // namespace loopbench
