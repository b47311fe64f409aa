#pragma once

// Treemap's growing map as a MapSnapshot (plots/map_snapshot.h): the bridge between the Slam2DDriver and
// the engine-neutral frame writer of plots (growing_map_frames.h), which must not know any engine.
//
// A snapshot is taken from the driver's stored estimates, which are the step's selective estimate (no extra
// estimate is computed, so a frame costs no step time and cannot change the run): poses still represented
// at their current estimate, dropped ones at the estimate they had when dropped.

#include <vector>

#include "loopbench/model/problem2d.h"
#include "loopbench/plots/floor_plan.h"
#include "loopbench/plots/frames.h"
#include "loopbench/plots/growing_map_frames.h"
#include "loopbench/plots/map_snapshot.h"
#include "loopbench/treemap/slam2d_driver.h"

namespace loopbench {

// What the driver has seen so far, in the problem's indices.
class Slam2DMapTracker {
 public:
  // `problem` is the input fed to the driver, one step per pose, with driver pose and landmark ids equal to
  // its pose and point indices (as treemap/solve.h and experiments/treemap_building cut it). What is needed
  // is copied.
  explicit Slam2DMapTracker(const Problem2D& problem);

  // After every step, in order: the step's pose, its edges to poses seen before and the landmarks it
  // observes. Throws std::invalid_argument for an unknown or repeated pose.
  void Observe(const Slam2DStepRecord& record);
  // The map after the steps observed so far (at least one), with the estimates `driver` holds now; the
  // step time and leaves come from driver.last_step().
  MapSnapshot Snapshot(const Slam2DDriver& driver) const;

  int steps() const { return static_cast<int>(poses_.size()); }

 private:
  int total_steps_ = 0;
  std::vector<std::vector<int>> edges_of_;      // pose index -> edges touching it
  std::vector<std::vector<int>> landmarks_of_;  // pose index -> points it observes
  std::vector<int> edge_from_, edge_to_;
  std::vector<bool> odometry_;    // per edge
  std::vector<int> poses_;        // in step order
  std::vector<int> position_;     // pose index -> position in poses_ (-1: not seen)
  std::vector<char> point_seen_;  // by point index
  std::vector<int> edges_;        // edges whose both ends are seen, in order of appearance
  std::vector<int> points_;       // in order of first observation
};

// Frames of treemap's growing map (`solve --engine treemap --frames`, `treemap_building --frames`): a
// TreemapSolveOptions::step_observer body that hands a snapshot to a GrowingMapFrameWriter when a frame is
// due. Frame counts, names, bounds and text: see growing_map_frames.h.
class TreemapFrameWriter {
 public:
  // As GrowingMapFrameWriter's constructor (and Slam2DMapTracker's on `problem`).
  TreemapFrameWriter(FrameOptions options, const Problem2D& problem, const Problem2D* truth = nullptr,
                     const FloorPlan* plan = nullptr);

  // Call it after every step, in order. Throws std::invalid_argument for an unknown or repeated pose,
  // InputError when a frame cannot be written or there would be more than 100000.
  void Observe(const Slam2DDriver& driver, const Slam2DStepRecord& record);

  // What the frame after the steps observed so far shows (for tests; Observe draws exactly this).
  MapScene Scene(const Slam2DDriver& driver) const { return writer_.Scene(tracker_.Snapshot(driver)); }

  int frames() const { return writer_.frames(); }
  int steps_observed() const { return tracker_.steps(); }
  const Bounds& world() const { return writer_.world(); }

 private:
  Slam2DMapTracker tracker_;
  GrowingMapFrameWriter writer_;
};

}  // namespace loopbench
