#pragma once

// The online methods of experiments/olson2007 and the one loop that feeds them a pose graph in pose order:
// sgd-incremental (sgd/incremental.h) and a batch Gauss-Newton solve of the data so far every k poses (the
// poses in between dead-reckoned). The loop times each Apply and, at every `every`-th pose and the last,
// copies the estimate (outside the timing).

#include <memory>
#include <string>
#include <vector>

#include "loopbench/model/problem2d.h"
#include "loopbench/model/step.h"
#include "loopbench/sgd/incremental.h"

namespace loopbench::olson2007 {

class OnlineMethod {
 public:
  virtual ~OnlineMethod() = default;
  virtual void Apply(const Step& step) = 0;
  // Every pose so far, in step order.
  virtual std::vector<SE2> Poses() const = 0;
  // Work counters of the last Apply, one per name of WorkNames.
  virtual std::vector<std::string> WorkNames() const = 0;
  virtual std::vector<long long> LastStepWork() const = 0;
};

std::unique_ptr<OnlineMethod> MakeSgdIncremental(const SgdIncrementalOptions& options);

// Each new pose starts at its link to the newest earlier pose composed onto that pose's estimate (as
// sgd-incremental starts it); after every k-th pose, SolveGaussNewton (default options) on every pose and
// link so far from the current estimate, pose 0 held. Work: the solve's factorisations (0 between solves).
// Throws std::invalid_argument for k < 1, observations, or a link to an unknown pose.
std::unique_ptr<OnlineMethod> MakeBatchEveryK(int k);

// The estimate at one checkpoint, and the step times and the largest work counters since the previous one.
struct Checkpoint {
  int poses = 0;
  std::vector<SE2> estimate;  // by rank
  double mean_step_seconds = 0, max_step_seconds = 0;
  std::vector<long long> max_work;  // by WorkNames
};

struct OnlineRun {
  std::vector<Checkpoint> checkpoints;
  double total_step_seconds = 0, mean_step_seconds = 0, max_step_seconds = 0;
  int slowest_step = -1;
};

// Feeds `problem` to `method` in pose order (ProblemStepSource); checkpoints at every `every`-th pose and
// the last (none when `every` is 0).
OnlineRun Feed(const Problem2D& problem, int every, OnlineMethod* method);

}  // namespace loopbench::olson2007
