// The 2-D driver's exact rotation of joined leaves (Slam2DOptions::rotate_joined_threshold, docs/treemap.md
// §1.11): a joined or sparsified leaf holds only relative measurements, so when the map around it has turned,
// its factor is re-expressed at the turned point instead of staying linearised where it was formed.

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "loopbench/treemap/linearize.h"
#include "loopbench/treemap/slam2d_driver.h"
#include "treemap/rotate_leaf.h"

namespace loopbench {

// The prior on the first pose is the one absolute measurement: it gets a leaf that is never integrable, so
// no join mixes it into a leaf that is rotated.
int Slam2DDriver::AddGaugeLeaf(int pose_variable, const SE2& x, const SE2& mean) {
  LeafBuilder builder;
  builder.Add({pose_variable, pose_variable + 1, pose_variable + 2},
              LinearizePosePrior(x, mean, prior_information_));
  return treemap_.AddLeaf(builder.Build(), /*integrable=*/false);
}

void Slam2DDriver::MarkFresh(const std::vector<int>& variables) {
  if (options_.rotate_joined_threshold <= 0) return;
  for (int v : variables) fresh_[static_cast<size_t>(v)] = counts_.steps;
}

// A sparsification takes variables out of a leaf in place: they leave its frame too.
void Slam2DDriver::DropUnused(JoinedFrame* frame) const {
  size_t kept = 0;
  for (size_t i = 0; i < frame->xs.size(); ++i) {
    if (treemap_.UseCount(frame->xs[i]) == 0) continue;
    frame->xs[kept] = frame->xs[i];
    if (frame->anchored) frame->point[kept] = frame->point[i];
    ++kept;
  }
  frame->xs.resize(kept);
  if (frame->anchored) frame->point.resize(kept);
}

int Slam2DDriver::RotateJoinedLeaves(int* fitted) {
  auto kind = [this](int v) {
    const int owner = owner_[static_cast<size_t>(v)];
    const int first = owner % 2 == 0 ? pose_var_[static_cast<size_t>(owner / 2)]
                                     : landmark_var_[static_cast<size_t>(owner / 2)];
    const int c = v - first;
    return c == 0 ? VariableKind::kPositionX : c == 1 ? VariableKind::kPositionY : VariableKind::kHeading;
  };
  auto positions = [this](const std::vector<int>& xs) {
    std::vector<Vector2> p;
    p.reserve(xs.size());
    for (int x : xs) p.emplace_back(estimate_[static_cast<size_t>(x)], estimate_[static_cast<size_t>(x) + 1]);
    return p;
  };
  const int last = counts_.steps - 1;  // the previous step's estimate (Step counted this one already)
  auto fresh = [this, last](const std::vector<int>& xs) {
    return std::all_of(xs.begin(), xs.end(), [this, last](int x) {
      return fresh_[static_cast<size_t>(x)] >= last && fresh_[static_cast<size_t>(x) + 1] >= last;
    });
  };
  // Leaves given out since the last call that the driver did not add are joined or sparsified ones.
  const int bound = treemap_.leaf_id_bound();
  for (int id = scanned_leaf_ids_; id < bound; ++id) {
    if (!treemap_.HasLeaf(id) || raw_.contains(id) || id == gauge_leaf_) continue;
    JoinedFrame frame;
    for (int v : treemap_.LeafVariables(id)) {
      if (kind(v) == VariableKind::kPositionX) frame.xs.push_back(v);
    }
    joined_.emplace(id, std::move(frame));
  }
  scanned_leaf_ids_ = bound;
  // Fit the joined leaves in turn from the cursor (dead ones are dropped on the way), at most the budget.
  std::vector<std::pair<double, int>> turned;  // (angle, leaf id)
  const size_t budget = options_.rotate_checks_per_step > 0
                            ? static_cast<size_t>(options_.rotate_checks_per_step)
                            : joined_.size();
  auto it = joined_.lower_bound(rotation_cursor_);
  size_t checked = 0;
  while (checked < budget && checked < joined_.size()) {
    if (it == joined_.end()) it = joined_.begin();
    if (!treemap_.HasLeaf(it->first)) {
      it = joined_.erase(it);
      continue;
    }
    // Only a leaf whose positions the last estimate wrote together is fitted, or anchored: with the
    // per-level estimate, the others mix positions estimated at different times.
    JoinedFrame& frame = it->second;
    DropUnused(&frame);
    if (fresh(frame.xs)) {
      if (!frame.anchored) {
        frame.point = positions(frame.xs);
        frame.anchored = true;
      } else {
        const double phi = FitRotation(frame.point, positions(frame.xs));
        if (std::abs(phi) > options_.rotate_joined_threshold) turned.emplace_back(phi, it->first);
      }
    }
    ++it, ++checked;
  }
  rotation_cursor_ = it == joined_.end() ? 0 : it->first;
  *fitted = static_cast<int>(checked);
  const auto cap = static_cast<size_t>(options_.rotate_max_leaves);
  if (cap > 0 && turned.size() > cap) {
    std::partial_sort(turned.begin(), turned.begin() + static_cast<long>(cap), turned.end(),
                      [](const auto& a, const auto& b) { return std::abs(a.first) > std::abs(b.first); });
    turned.resize(cap);
  }
  for (const auto& [phi, id] : turned) {
    TreemapLeaf leaf = treemap_.leaf(id);
    RotateLeaf(phi, kind, &leaf);
    treemap_.UpdateLeaf(id, std::move(leaf));
    const Matrix2 r = Rotation(phi);  // about the origin, as the rows were
    for (Vector2& p : joined_.at(id).point) p = r * p;
  }
  const int rotated = static_cast<int>(turned.size());
  counts_.rotated_leaves += rotated;
  return rotated;
}

}  // namespace loopbench
