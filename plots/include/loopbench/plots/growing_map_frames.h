#pragma once

// Video frames of a map as an incremental engine grows it (`solve --engine treemap --frames`,
// `treemap_building --frames`): a frame after every `every`-th step and after the last, DIR/frame_00000.png,
// ... (FrameWriter's names), in world bounds fixed before the first frame (the input's estimate, the truth
// and the plan, padded by 10 %). The engine is not seen here: its adapter hands over a MapSnapshot
// (map_snapshot.h) when Due() says a frame is due. A frame shows the snapshot (trajectory, edges, landmarks,
// the current pose with its heading and rays), the truth of what has been seen and the plan underneath,
// and a progress bar. What frames show and when: docs/figures.md §Video frames.

#include <memory>
#include <string>
#include <vector>

#include "loopbench/model/problem2d.h"
#include "loopbench/plots/floor_plan.h"
#include "loopbench/plots/frames.h"
#include "loopbench/plots/map_snapshot.h"
#include "loopbench/plots/renderer.h"
#include "loopbench/plots/scene.h"

namespace loopbench {

namespace palette {
// Not in scene.h's palette because only growing maps have a "current" pose.
inline constexpr Colour kCurrentPose{227, 119, 194, 255};  // pink
inline constexpr Colour kProgressTrack{220, 220, 220, 255};
}  // namespace palette

class GrowingMapFrameWriter {
 public:
  // `problem` is the input the engine grows its map from, one step per pose; snapshots index into it.
  // `truth` (same ids) and `plan` are optional. What the frames need is copied: none of them has to outlive
  // the writer. Removes frame files of an earlier run as FrameWriter does; throws as FrameWriter's
  // constructor.
  GrowingMapFrameWriter(FrameOptions options, const Problem2D& problem, const Problem2D* truth = nullptr,
                        const FloorPlan* plan = nullptr);

  // Whether the frame after step `steps` (1-based: steps done) is drawn: a multiple of `every`, or the last
  // step; a run of S steps gets ceil(S / every) frames.
  bool Due(int steps) const;
  // Draws `snapshot` as the next frame. Throws std::invalid_argument for a snapshot that indexes outside the
  // problem, InputError when the frame cannot be written or there would be more than 100000.
  void Write(const MapSnapshot& snapshot);

  // What the frame of `snapshot` shows, without the current pose's highlight (for tests; Write draws it).
  MapScene Scene(const MapSnapshot& snapshot) const;

  int frames() const { return frames_; }
  int total_steps() const { return total_steps_; }
  const Bounds& world() const { return world_; }

 private:
  void Check(const MapSnapshot& snapshot) const;

  FrameOptions options_;
  std::string source_;
  int total_steps_ = 0;
  Bounds world_;
  std::vector<Segment> walls_, doors_;
  std::vector<Vector2> truth_pose_;   // by pose index (NaN: not in the truth)
  std::vector<Vector2> truth_point_;  // by point index
  std::unique_ptr<Renderer> renderer_;
  int frames_ = 0;
};

}  // namespace loopbench
