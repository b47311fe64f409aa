// The 2-D driver's revisit filter (Slam2DOptions::filter_revisits, docs/treemap.md §1.9): a step that sees
// only settled landmarks (first seen settle_steps ago) keeps its observations of one leaf's landmarks, and
// its links only when that leaf also holds the landmarks the last such step kept, so that driving the same
// map again adds information inside the leaves instead of couplings between them.

#include <algorithm>
#include <map>
#include <vector>

#include "loopbench/treemap/slam2d_driver.h"

namespace loopbench {

void Slam2DDriver::FilterRevisit(RawLeaf* raw) {
  constexpr int kMinKept = 2;  // observations that still fix the pose against the leaf's landmarks
  std::map<int, int> votes;    // leaf id -> the step's landmarks it holds
  std::vector<std::vector<int>> holders;
  for (const Observation& obs : raw->observations) {
    if (landmark_var_[obs.point] > pose_var_[raw->pose]) {  // first seen in this step: exploring
      revisit_points_.clear();
      return;
    }
    // Not settled yet (ids grow with time, so the oldest unsettled id bounds them): the map is still being
    // built around it, and what exploration measures, loop closures included, is kept whole.
    if (!unsettled_.empty() && landmark_var_[obs.point] >= unsettled_.front().second) return;
    std::vector<int> leaves = treemap_.LeavesUsing(landmark_var_[obs.point]);
    std::erase_if(leaves,
                  [&](int id) { return std::find(window_.begin(), window_.end(), id) != window_.end(); });
    if (leaves.empty()) return;  // held by the window alone: still being mapped
    for (int id : leaves) ++votes[id];
    holders.push_back(std::move(leaves));
  }
  int home = -1, most = 0;
  for (const auto& [id, count] : votes) {
    if (count > most) most = count, home = id;
  }
  if (most < kMinKept) return;
  std::vector<Observation> kept;
  for (size_t i = 0; i < raw->observations.size(); ++i) {
    if (std::find(holders[i].begin(), holders[i].end(), home) != holders[i].end()) {
      kept.push_back(raw->observations[i]);
    }
  }
  counts_.revisit_observations_dropped += static_cast<std::int64_t>(raw->observations.size() - kept.size());
  raw->observations = std::move(kept);
  // The previous pose would be shared by the leaves of two parts of the map: cut the odometry there.
  const bool moved_on = std::any_of(revisit_points_.begin(), revisit_points_.end(), [&](int point) {
    const std::vector<int> leaves = treemap_.LeavesUsing(landmark_var_[point]);
    return std::find(leaves.begin(), leaves.end(), home) == leaves.end();
  });
  if (moved_on) {
    counts_.revisit_links_dropped += static_cast<std::int64_t>(raw->links.size());
    raw->links.clear();
  }
  revisit_points_.clear();
  for (const Observation& obs : raw->observations) revisit_points_.push_back(obs.point);
}

void Slam2DDriver::SettleLandmarks() {
  while (!unsettled_.empty() && unsettled_.front().first + options_.settle_steps <= counts_.steps) {
    treemap_.SetSettled(unsettled_.front().second);
    treemap_.SetSettled(unsettled_.front().second + 1);
    unsettled_.pop_front();
  }
}

}  // namespace loopbench
