#pragma once

// Step: the incremental view of a 2-D SLAM problem, what a robot delivers at one time step. A StepSource
// yields steps in driving order; the incremental engines (treemap's driver, the EKF) consume them, and the
// generators and file readers produce them. Pose and landmark numbers in a step are the source's ids.

#include <memory>
#include <vector>

#include "loopbench/model/problem2d.h"

namespace loopbench {

struct Step {
  int pose = 0;   // a new pose id
  int level = 0;  // the story: the level of every variable this step creates (selective estimates)
  // First step only: where the first pose is (the mean of its prior, which fixes the gauge).
  SE2 first_pose;
  // Relative-pose links, each joining `pose` to an earlier pose (either way round); empty on the first step
  // only. The odometry from the previous pose is one of them.
  std::vector<PoseEdge> links;
  // Landmarks observed from `pose` (Observation::pose == pose, Observation::point the landmark id).
  std::vector<Observation> observations;
};

class StepSource {
 public:
  virtual ~StepSource() = default;
  // The next step into *step, or false when the run is over.
  virtual bool Next(Step* step) = 0;
};

// Steps held in memory, in order.
class VectorStepSource : public StepSource {
 public:
  explicit VectorStepSource(std::vector<Step> steps) : steps_(std::move(steps)) {}
  bool Next(Step* step) override;

 private:
  std::vector<Step> steps_;
  size_t next_ = 0;
};

// A batch problem replayed as the robot's steps, in pose id order: step k is the pose of rank k (driver ids =
// problem indices), holding every pose edge whose newer pose (in id order) is that pose, whichever way round
// the file writes it, and every observation made from it; the first step's first_pose is the first pose's
// estimate in the problem. The problem must outlive the source.
class ProblemStepSource : public StepSource {
 public:
  // Throws InputError (file, the pose's line) when some pose after the first has no edge to an earlier pose
  // in id order.
  explicit ProblemStepSource(const Problem2D& problem);
  bool Next(Step* step) override;

  int size() const { return static_cast<int>(order_.size()); }
  int first_pose() const { return order_.empty() ? -1 : order_.front(); }
  // True when every pose edge joins poses adjacent in id order (pure odometry, no loop closures).
  bool odometry_only() const { return odometry_only_; }

 private:
  const Problem2D& problem_;
  std::vector<int> order_;                      // rank -> pose index
  std::vector<std::vector<int>> edges_;         // rank -> edge indices
  std::vector<std::vector<int>> observations_;  // rank -> observation indices
  bool odometry_only_ = true;
  size_t next_ = 0;
};

// Every step of a ProblemStepSource (same throws).
std::vector<Step> RobotSteps(const Problem2D& problem);

// The landmark ids a step source reveals are dense and in order of first sighting; this counts them.
int LandmarksAfter(const Step& step, int landmarks_before);

}  // namespace loopbench
