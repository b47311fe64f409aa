#include "snapshot.h"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <utility>

#include "loopbench/experiments/run_support.h"
#include "loopbench/plots/floor_plan.h"
#include "loopbench/plots/frames.h"
#include "loopbench/plots/osmesa_renderer.h"
#include "loopbench/plots/png.h"
#include "loopbench/plots/scene.h"
#include "loopbench/treemap/slam2d_driver.h"

namespace loopbench::million_loop {

using nlohmann::json;

void StartStory::Observe(const MillionStep& step) {
  if (level_ < 0) level_ = step.level, tower_ = step.tower, story_ = step.story;
  if (step.level != level_) return;
  if (steps_on_level_++ % 4 == 0) true_path_.push_back(step.true_pose.translation());
  for (const Observation& obs : step.observations) {
    if (obs.point >= static_cast<int>(known_.size())) known_.resize(obs.point + 1, 0);
    char& k = known_[static_cast<size_t>(obs.point)];
    if (k || world_.LandmarkLevel(obs.point) != level_) continue;
    k = 1;
    landmarks_.push_back(obs.point);
  }
}

StartStory::Snapshot StartStory::Take(const Slam2DDriver& driver, int step) const {
  Snapshot s;
  s.step = step;
  for (int id : landmarks_) {
    if (!driver.HasLandmark(id)) continue;  // first seen by the step not yet taken
    s.ids.push_back(id);
    s.estimates.push_back(driver.LandmarkEstimate(id));
  }
  return s;
}

void StartStory::TakeBefore(const Slam2DDriver& driver, int step) { before_ = Take(driver, step); }
void StartStory::TakeAfter(const Slam2DDriver& driver, int step) { after_ = Take(driver, step); }

void StartStory::SetChecks(StoryCheck before, StoryCheck after) {
  before_.check = std::move(before);
  after_.check = std::move(after);
}

json StartStory::WriteSnapshot(const std::string& name, const Snapshot& snap, const FloorPlan& plan,
                               OsmesaRenderer& renderer, const std::string& dir,
                               const json& provenance) const {
  const bool judged = !snap.ids.empty() && snap.check.optimum.size() == snap.ids.size();
  double sum = 0, worst = 0, judged_difference = 0;
  json landmarks = json::array();
  MapScene scene;
  scene.walls = plan.walls;
  scene.doors = plan.doors;
  scene.truth_trajectory = true_path_;
  for (size_t i = 0; i < snap.ids.size(); ++i) {
    const Vector2 truth = world_.TrueLandmark(snap.ids[i]), estimate = snap.estimates[i];
    const double e = (estimate - truth).norm();
    sum += e * e;
    worst = std::max(worst, e);
    json row = {snap.ids[i], estimate.x(), estimate.y(), truth.x(), truth.y()};
    if (judged) {
      const Vector2& best = snap.check.optimum[i];
      row.push_back(best.x()), row.push_back(best.y());
      scene.landmarks_optimum.push_back(best);
      judged_difference = std::max(judged_difference, (snap.check.estimate[i] - estimate).norm());
    }
    landmarks.push_back(row);
    scene.landmarks.push_back(estimate);
    scene.landmarks_truth.push_back(truth);
  }
  const double rms = snap.ids.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(snap.ids.size()));
  json summary = {{"step", snap.step},
                  {"level", level_},
                  {"landmarks", snap.ids.size()},
                  {"rms_error_vs_truth_m", rms},
                  {"max_error_vs_truth_m", worst}};
  std::string caption =
      "million_loop: start story " + name + " the final loop, step " + std::to_string(snap.step);
  if (judged) {
    // Judged: the tree's full estimate at that moment; drawn: the driver's stored (level) estimate.
    summary["judged_estimate_max_difference_m"] = judged_difference;
    summary["against_optimum"] = snap.check.json;
    scene.caption = (name == "before" ? "before its final loop: treemap (red) vs the optimum of steps 0-" +
                                            std::to_string(snap.step - 1)
                                      : std::string("after the run: treemap (red) vs the optimum of all")) +
                    " (blue), truth light green";
    caption = "million_loop --quick: start story " + scene.caption;
  }
  const std::string png = dir + "/start_" + name + ".png";
  try {
    MapLegend legend;
    const Image image = DrawMap(scene, renderer, DrawMapOptions{}, &legend);
    std::map<std::string, std::string> text = legend.TextChunks();
    text.merge(ProvenanceText(provenance));
    text["Caption"] = caption;
    WritePng(image, png, text);
    summary["png"] = png;
  } catch (const std::exception& e) {
    summary["png_error"] = e.what();
  }
  json full = summary;
  full[judged ? "landmarks_id_x_y_truex_truey_optx_opty" : "landmarks_id_x_y_truex_truey"] = landmarks;
  full["provenance"] = provenance;  // the run's, so that the file stands on its own
  experiments::WriteJson(dir + "/start_" + name + ".json", full, -1);
  return summary;
}

void StartStory::Write(const std::string& dir, json* out) const {
  const FloorPlan plan = ParseFloorPlan(world_.FloorPlanJson(tower_, story_).dump(), "million floor plan");
  json snapshots = json::object();
  OsmesaRenderer renderer;
  for (const auto& [name, snap] : {std::pair{"before", &before_}, std::pair{"after", &after_}}) {
    snapshots[name] = snap->step < 0 ? json(nullptr)
                                     : WriteSnapshot(name, *snap, plan, renderer, dir, (*out)["provenance"]);
  }
  (*out)["snapshots"] = snapshots;
}

}  // namespace loopbench::million_loop
