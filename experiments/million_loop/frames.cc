#include "frames.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <utility>

#include "loopbench/plots/floor_plan.h"
#include "loopbench/plots/png.h"
#include "loopbench/plots/scene.h"
#include "loopbench/treemap/slam2d_driver.h"

namespace loopbench::million_loop {

LevelFrames::LevelFrames(const FrameOptions& options, const MillionWorld& world,
                         std::map<std::string, std::string> text)
    : options_(options), world_(world), text_(std::move(text)) {
  if (!options_.dir.empty()) std::filesystem::create_directories(options_.dir);
}

void LevelFrames::Observe(const MillionStep& step, const Slam2DDriver& driver) {
  if (options_.dir.empty()) return;
  if (step.level >= static_cast<int>(level_landmarks_.size())) level_landmarks_.resize(step.level + 1);
  for (const Observation& obs : step.observations) {
    if (obs.point >= static_cast<int>(seen_.size())) seen_.resize(obs.point + 1, 0);
    if (seen_[static_cast<size_t>(obs.point)]) continue;
    seen_[static_cast<size_t>(obs.point)] = 1;
    const int level = world_.LandmarkLevel(obs.point);
    if (level >= static_cast<int>(level_landmarks_.size())) level_landmarks_.resize(level + 1);
    level_landmarks_[static_cast<size_t>(level)].push_back(obs.point);
  }
  const int t = step.pose;
  if (t < options_.from || (options_.to >= 0 && t > options_.to) ||
      (t - options_.from) % options_.every != 0) {
    return;
  }
  const FloorPlan plan =
      ParseFloorPlan(world_.FloorPlanJson(step.tower, step.story).dump(), "million floor plan");
  MapScene scene;
  scene.walls = plan.walls;
  scene.doors = plan.doors;
  Bounds window;
  for (const Segment& s : plan.walls) window.Extend(s.a), window.Extend(s.b);
  const double margin = 0.15 * std::max(window.width(), window.height());
  window.min_x -= margin, window.min_y -= margin, window.max_x += margin, window.max_y += margin;
  for (int id : level_landmarks_[static_cast<size_t>(step.level)]) {
    if (!driver.HasLandmark(id)) continue;
    scene.landmarks.push_back(driver.LandmarkEstimate(id));
    scene.landmarks_truth.push_back(world_.TrueLandmark(id));
  }
  // The robot: its estimated pose as a short heading stroke (drawn as the trajectory).
  const SE2 x = driver.PoseEstimate(t);
  scene.trajectory = {x.translation(),
                      x.translation() + 1.5 * Vector2(std::cos(x.theta()), std::sin(x.theta()))};
  scene.truth_trajectory = {step.true_pose.translation()};
  DrawMapOptions draw;
  draw.width = options_.width;
  draw.height = options_.height;
  draw.content = window;
  MapLegend legend;
  const Image image = DrawMap(scene, renderer_, draw, &legend);
  std::map<std::string, std::string> text = legend.TextChunks();
  text.insert(text_.begin(), text_.end());
  text["step"] = std::to_string(t);
  text["Caption"] = "million_loop: step " + std::to_string(t) + ", tower " + std::to_string(step.tower) +
                    " story " + std::to_string(step.story) + ", " + std::to_string(scene.landmarks.size()) +
                    " landmarks on this story";
  char name[32];
  std::snprintf(name, sizeof(name), "frame_%05d.png", written_);
  WritePng(image, options_.dir + "/" + name, text);
  ++written_;
}

}  // namespace loopbench::million_loop
