#pragma once

// What an incremental engine's map looks like after one of its steps, in terms of the input problem and
// independent of the engine: the poses so far in step order with their current estimates, the pose-pose
// edges between them, the landmarks observed so far, the current (newest) pose and the landmarks it
// observes. GrowingMapFrameWriter (growing_map_frames.h) draws it; each engine's adapter fills it (treemap's
// is in experiments/common, loopbench/experiments/map_snapshot.h).
//
// Indices are the input Problem2D's pose and point indices (not ids), so that the writer can match truth.

#include <limits>
#include <map>
#include <string>
#include <vector>

#include "loopbench/geometry/se2.h"

namespace loopbench {

struct MapSnapshot {
  struct Pose {
    int index = 0;  // into Problem2D::poses
    SE2 estimate;
  };
  struct Edge {
    int from = 0, to = 0;  // positions in `poses`
    bool odometry = true;  // else a loop closure (Problem2D::OdometryMask)
  };
  struct Landmark {
    int index = 0;  // into Problem2D::points
    // NaN while the engine has no estimate of it yet (its truth is still drawn).
    Vector2 estimate = Vector2::Constant(std::numeric_limits<double>::quiet_NaN());
  };

  int steps = 0;                      // steps done so far (1-based); the frame is "after step `steps`"
  std::vector<Pose> poses;            // in step order; the last one is the current pose
  std::vector<Edge> edges;            // edges whose both poses are in `poses`, in order of appearance
  std::vector<Landmark> landmarks;    // in order of first observation
  std::vector<Vector2> current_rays;  // estimates of the landmarks the current pose observes (ray ends)
  double step_seconds = std::numeric_limits<double>::quiet_NaN();  // the step's time; NaN: unknown
  std::map<std::string, std::string> text;  // engine-specific PNG text chunks (e.g. treemap's "leaves")
};

}  // namespace loopbench
