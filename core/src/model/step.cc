#include "loopbench/model/step.h"

#include <algorithm>
#include <cstdlib>

#include "loopbench/model/input_error.h"

namespace loopbench {

bool VectorStepSource::Next(Step* step) {
  if (next_ >= steps_.size()) return false;
  *step = steps_[next_++];
  return true;
}

ProblemStepSource::ProblemStepSource(const Problem2D& problem) : problem_(problem) {
  order_ = problem.PosesById();
  const size_t n = order_.size();
  std::vector<int> rank(n);
  for (size_t k = 0; k < n; ++k) rank[static_cast<size_t>(order_[k])] = static_cast<int>(k);
  edges_.resize(n);
  observations_.resize(n);
  for (size_t e = 0; e < problem.edges.size(); ++e) {
    const int a = rank[static_cast<size_t>(problem.edges[e].from)];
    const int b = rank[static_cast<size_t>(problem.edges[e].to)];
    edges_[static_cast<size_t>(std::max(a, b))].push_back(static_cast<int>(e));
    if (std::abs(a - b) != 1) odometry_only_ = false;
  }
  for (size_t o = 0; o < problem.observations.size(); ++o) {
    const int r = rank[static_cast<size_t>(problem.observations[o].pose)];
    observations_[static_cast<size_t>(r)].push_back(static_cast<int>(o));
  }
  for (size_t k = 1; k < n; ++k) {
    if (!edges_[k].empty()) continue;
    const PoseVertex& pose = problem.poses[static_cast<size_t>(order_[k])];
    throw InputError(problem.source, pose.line,
                     "pose " + std::to_string(pose.id) +
                         " has no edge to a pose with a lower id (the poses are added in id order, each "
                         "linked to an earlier one)");
  }
}

bool ProblemStepSource::Next(Step* step) {
  if (next_ >= order_.size()) return false;
  const size_t k = next_++;
  step->pose = order_[k];
  step->level = 0;
  step->first_pose = problem_.poses[static_cast<size_t>(step->pose)].estimate;
  step->links.clear();
  for (int e : edges_[k]) step->links.push_back(problem_.edges[static_cast<size_t>(e)]);
  step->observations.clear();
  for (int o : observations_[k]) step->observations.push_back(problem_.observations[static_cast<size_t>(o)]);
  return true;
}

std::vector<Step> RobotSteps(const Problem2D& problem) {
  ProblemStepSource source(problem);
  std::vector<Step> steps(static_cast<size_t>(source.size()));
  for (Step& step : steps) source.Next(&step);
  return steps;
}

int LandmarksAfter(const Step& step, int landmarks_before) {
  int count = landmarks_before;
  for (const Observation& o : step.observations) count = std::max(count, o.point + 1);
  return count;
}

}  // namespace loopbench
