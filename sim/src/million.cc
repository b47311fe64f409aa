// The million-landmark world (million.h): options, statistics, the public accessors and the original
// run's reference numbers. The tour is in million_world.cc, the plan in million_plan.cc, the sensor in
// million_sensor.cc.

#include "loopbench/sim/million.h"

#include <cmath>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "loopbench/model/invalid.h"
#include "loopbench/report/json_fields.h"
#include "million_internal.h"
#include "sim_common.h"

namespace loopbench {

bool MillionOptions::IsValid(std::string* error) const {
  using sim_internal::Positive;
  if (towers < 1 || towers > 64) return Invalid(error, "towers must be in [1, 64]");
  if (stories < 1 || stories > 1000) return Invalid(error, "stories must be in [1, 1000]");
  if (static_cast<long long>(towers) * stories > 4000)
    return Invalid(error, "towers * stories must be at most 4000 (landmark ids are 32-bit)");
  if (!(Positive(sigma_bearing_degrees) && Positive(sigma_range_fraction)))
    return Invalid(error, "sigma_bearing_degrees and sigma_range_fraction must be positive");
  if (!(Positive(elevator_sigma_xy) && Positive(elevator_sigma_theta)))
    return Invalid(error, "elevator_sigma_xy and elevator_sigma_theta must be positive");
  if (!(step_length >= 0.05 && step_length <= 1.0))
    return Invalid(error, "step_length must be in [0.05, 1] m");
  return sim_internal::ValidSensorAndRobot(sensor_range, 10, sensor_fov_degrees, odometry_sigma, robot_radius,
                                           error);
}

LOOPBENCH_JSON_FIELDS(MillionOptions, seed, towers, stories, sensor_range, sensor_fov_degrees,
                      sigma_bearing_degrees, sigma_range_fraction, odometry_sigma, robot_radius,
                      elevator_sigma_xy, elevator_sigma_theta, step_length)

nlohmann::json MillionOptions::ToJson() const { return *this; }

nlohmann::json MillionStats::ToJson() const {
  return {{"n", landmarks},
          {"m", observations},
          {"p", poses},
          {"measurement_rows", 2 * observations},
          {"elevator_rides", elevator_rides},
          {"story_visits", story_visits},
          {"path_length", path_length},
          {"turn_steps", turn_steps},
          {"mean_observations_per_pose", poses > 0 ? static_cast<double>(observations) / poses : 0.0},
          {"max_observations_per_pose", max_observations_per_step},
          {"poses_without_observation", poses_without_observation}};
}

nlohmann::json FreseMillionReferenceStats() {
  return {{"source", "Frese & Schroeder, IROS 2006; run F logs, docs/treemap.md §3b"},
          {"n", 1032271},
          {"m", 14463587},
          {"p", 3708301},
          {"elevate_to_transitions", 880},
          {"path_length_estimate", 1.0e6},
          {"path_length_note", "estimated as p x 0.274 m (docs/treemap.md §3b), not stated in the sources"},
          {"single_story_loop",
           {{"steps", 8398},
            {"path_length", 2304.7},
            {"mean_step", 0.274},
            {"observations_per_step", 3.9},
            {"landmarks", 2582},
            {"landmarks_seen", 2568}}},
          {"story_size", "85 m x 92 m (mzhlevel3.ppm, 341 x 369 px at 0.25 m)"},
          {"poses_marginalized", 3659611},
          {"poses_sparsified", 285968},
          {"max_step_ms", 20.997},
          {"max_full_estimate_ms", 420.9},
          {"memory_mb_end", 1050.6}};
}

MillionWorld::MillionWorld(const MillionOptions& options) {
  if (std::string why; !options.IsValid(&why)) throw std::invalid_argument("MillionOptions: " + why);
  impl_ = std::make_unique<Impl>(options);
}
MillionWorld::~MillionWorld() = default;
MillionWorld::MillionWorld(MillionWorld&&) noexcept = default;
MillionWorld& MillionWorld::operator=(MillionWorld&&) noexcept = default;

const MillionStats& MillionWorld::stats() const { return impl_->stats; }
int MillionWorld::total_poses() const { return impl_->total_poses; }
int MillionWorld::landmarks_per_story() const { return static_cast<int>(impl_->story.landmarks.size()); }

Vector2 MillionWorld::TrueLandmark(int id) const { return impl_->true_landmarks.at(id); }
int MillionWorld::LandmarkLevel(int id) const { return impl_->landmark_levels.at(id); }

std::vector<Vector2> MillionWorld::StoryLandmarks(int tower, int story) const {
  const Impl& w = *impl_;
  if (tower < 0 || tower >= w.options.towers || story < 0 || story >= w.options.stories)
    throw std::out_of_range("MillionWorld::StoryLandmarks: no such story");
  std::vector<Vector2> out;
  if (story == 0) {
    for (size_t i = 0; i < w.ground_owner.size(); ++i) {
      if (w.ground_owner[i] == tower) out.push_back(w.ground.landmarks()[i]);
    }
  } else {
    for (const Vector2& p : w.story.landmarks)
      out.push_back(p + Vector2(tower * million_internal::kTowerPitch, 0));
  }
  return out;
}

nlohmann::json MillionWorld::FloorPlanJson(int tower, int story) const {
  const Impl& w = *impl_;
  if (tower < 0 || tower >= w.options.towers || story < 0 || story >= w.options.stories)
    throw std::out_of_range("MillionWorld::FloorPlanJson: no such story");
  const double x0 = tower * million_internal::kTowerPitch;
  const Vector2 offset(x0, 0);
  nlohmann::json walls = nlohmann::json::array(), doors = nlohmann::json::array();
  auto add = [](nlohmann::json& list, const Vector2& a, const Vector2& b) {
    list.push_back({a.x(), a.y(), b.x(), b.y()});
  };
  for (const auto& s : w.story.walls) add(walls, s.a + offset, s.b + offset);
  for (const auto& s : w.story.doors) add(doors, s.a + offset, s.b + offset);
  if (story > 0) {
    add(walls, w.story.passage_floor_wall.a + offset, w.story.passage_floor_wall.b + offset);
  } else {  // this tower's share of the ground corridor, clipped to the share
    const double lo = x0 - (million_internal::kTowerPitch - million_internal::kStoryWidth) / 2;
    const double hi = lo + million_internal::kTowerPitch;
    for (const auto& s : w.corridor_walls) {
      if (s.a.x() == s.b.x()) {
        if (s.a.x() >= lo && s.a.x() < hi) add(walls, s.a, s.b);
        continue;
      }
      const double a = std::max(std::min(s.a.x(), s.b.x()), lo), b = std::min(std::max(s.a.x(), s.b.x()), hi);
      if (b > a) add(walls, Vector2(a, s.a.y()), Vector2(b, s.b.y()));
    }
  }
  return {{"walls", walls}, {"doors", doors}};
}

}  // namespace loopbench
