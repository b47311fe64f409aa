#pragma once

// Video frames of treemap's map as it grows (`solve --engine treemap --frames`, `treemap_building
// --frames`): after step s (1-based: steps done) a frame when s is a multiple of `every`, and after the last
// step, so a run of S steps writes ceil(S / every) frames, DIR/frame_00000.png, ... (FrameWriter's names).
//
// A frame shows what the robot knows after that step, from the driver's stored estimates, which are the
// step's selective estimate (no extra estimate is computed, so the frame costs no step time and cannot
// change the run): the trajectory so far in step order (poses still represented at their current estimate,
// dropped ones at the estimate they had when dropped, drawn the same), the edges between poses added so
// far, the landmarks observed so far, and the current pose highlighted (a dot, its heading, rays to the
// landmarks it observes). Optionally the floor plan and the truth of what has been seen so far underneath.
// A bar along the top edge grows with the steps done. The caption (step, landmarks, step time) goes into
// the PNG's "Caption" chunk, not into the pixels (no font dependency; see renderer.h).
//
// The world bounds are fixed before the first frame: the input's estimate (dead reckoning), the truth and
// the plan, padded by 10 %, so the video does not jump.

#include <string>
#include <vector>

#include "loopbench/model/problem2d.h"
#include "loopbench/plots/floor_plan.h"
#include "loopbench/plots/frames.h"
#include "loopbench/plots/renderer.h"
#include "loopbench/plots/scene.h"
#include "loopbench/treemap/slam2d_driver.h"

namespace loopbench {

namespace palette {
// Not in scene.h's table because only growing maps have a "current" pose.
inline constexpr Colour kCurrentPose{227, 119, 194, 255};  // pink
inline constexpr Colour kProgressTrack{220, 220, 220, 255};
}  // namespace palette

class TreemapFrameWriter {
 public:
  // `problem` is the input fed to the driver, one step per pose, with driver pose and landmark ids equal to
  // its pose and point indices (as treemap/solve.h and experiments/treemap_building cut it). `truth` (same
  // ids) and `plan` are optional. What the frames need is copied: none of them has to outlive the writer.
  // Removes frame files of an earlier run as FrameWriter does; throws as FrameWriter's constructor.
  TreemapFrameWriter(FrameOptions options, const Problem2D& problem, const Problem2D* truth = nullptr,
                     const FloorPlan* plan = nullptr);

  // A TreemapSolveOptions::step_observer body; call it after every step, in order. Throws InputError when
  // a frame cannot be written or there would be more than 100000.
  void Observe(const Slam2DDriver& driver, const Slam2DStepRecord& record);

  // What the frame after the steps observed so far shows (for tests; Observe draws exactly this).
  MapScene Scene(const Slam2DDriver& driver) const;

  int frames() const { return frames_; }
  int steps_observed() const { return static_cast<int>(poses_.size()); }
  const Bounds& world() const { return world_; }

 private:
  void Write(const Slam2DDriver& driver, const Slam2DStepRecord& record);

  FrameOptions options_;
  std::string source_;
  int total_steps_ = 0;
  Bounds world_;
  std::vector<Segment> walls_, doors_;
  std::vector<std::vector<int>> edges_of_;      // pose index -> edges touching it
  std::vector<std::vector<int>> landmarks_of_;  // pose index -> points it observes
  std::vector<int> edge_from_, edge_to_;
  std::vector<bool> odometry_;                // per edge
  std::vector<Vector2> truth_pose_;           // by pose index (NaN: not in the truth)
  std::vector<Vector2> truth_point_;          // by point index
  std::vector<int> poses_;                    // in step order
  std::vector<char> pose_seen_, point_seen_;  // by index
  std::vector<int> edges_;                    // edges whose both ends are seen, in order of appearance
  std::vector<int> points_;                   // in order of first observation
  int frames_ = 0;
};

}  // namespace loopbench
