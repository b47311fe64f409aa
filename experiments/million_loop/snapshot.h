#pragma once

// The start story's map before the final loop closes and after the run (the original's snapshots .02360
// and .02663 of story 0): landmark estimates of the start level beside their truth, the true path driven
// on that level, the floor plan. Written as JSON (the numbers) and PNG (OSMesa). With the quick mode's
// check (SetChecks), each is also drawn against its optimum, the truth lighter behind: figure (c).

#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "check.h"
#include "loopbench/plots/floor_plan.h"
#include "loopbench/plots/osmesa_renderer.h"
#include "loopbench/sim/million.h"

namespace loopbench {
class Slam2DDriver;
}

namespace loopbench::million_loop {

class StartStory {
 public:
  explicit StartStory(const MillionWorld& world) : world_(world) {}

  // Every step, before the driver takes it: the start level's landmarks and true path.
  void Observe(const MillionStep& step);
  int level() const { return level_; }
  // Copies the start level's landmark estimates (overwriting an earlier "before").
  void TakeBefore(const Slam2DDriver& driver, int step);
  void TakeAfter(const Slam2DDriver& driver, int step);
  const std::vector<int>& before_ids() const { return before_.ids; }
  const std::vector<int>& after_ids() const { return after_.ids; }
  // The snapshots judged against optima (CheckAgainstCeres), drawn and written by Write.
  void SetChecks(StoryCheck before, StoryCheck after);
  // start_{before,after}.{json,png} under dir; a summary into (*out)["snapshots"].
  // A map that cannot be rendered (no OSMesa context) is reported in the JSON and skipped.
  void Write(const std::string& dir, nlohmann::json* out) const;

 private:
  struct Snapshot {
    int step = -1;
    std::vector<int> ids;
    std::vector<Vector2> estimates;
    StoryCheck check;
  };
  Snapshot Take(const Slam2DDriver& driver, int step) const;
  // start_<name>.{json,png}; returns the summary.
  nlohmann::json WriteSnapshot(const std::string& name, const Snapshot& snap, const FloorPlan& plan,
                               OsmesaRenderer& renderer, const std::string& dir,
                               const nlohmann::json& provenance) const;

  const MillionWorld& world_;
  int level_ = -1, tower_ = 0, story_ = 0;
  std::vector<char> known_;  // landmark id -> on the start level and seen
  std::vector<int> landmarks_;
  std::vector<Vector2> true_path_;  // every 4th step on the start level
  int steps_on_level_ = 0;
  Snapshot before_, after_;
};

}  // namespace loopbench::million_loop
