// The 2-D driver's fluid relinearisation (Slam2DOptions::relinearize_threshold, relinearize_error and
// relinearize_max_drift, docs/treemap.md §1.11): before each step's Update, the held leaves whose estimate
// drifted from their linearisation point, or whose linear model no longer fits their measurements, are
// relinearised. Only leaves whose variables moved past their margins are looked at.

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "loopbench/treemap/slam2d_driver.h"

namespace loopbench {

void Slam2DDriver::SetMargin(RawLeaf* raw, double margin) {
  raw->margin = margin;
  raw->moved_at.resize(raw->variables.size());
  for (size_t i = 0; i < raw->variables.size(); ++i) {
    const auto v = static_cast<size_t>(raw->variables[i]);
    raw->moved_at[i] = moved_[v];
    trigger_[v] = std::min(trigger_[v], moved_[v] + margin);
  }
}

// A leaf's drift (from its linearisation point or its last check) grows by at most the distance its
// variables' estimates moved since it was examined, so a variable can make a leaf due only once its own
// movement passes the leaf's margin: trigger_ holds the least such value over the leaves using it.
void Slam2DDriver::WriteEstimate(int variable, double value) {
  const auto v = static_cast<size_t>(variable);
  if (options_.fluid()) {
    const double change = std::abs(value - estimate_[v]);
    if (change > 0.0) {  // also false for a first value (NaN before)
      moved_[v] += change;
      // The slack covers the rounding of the sums; an early look only costs the look.
      if (moved_[v] + 1e-9 * (1.0 + moved_[v]) > trigger_[v]) {
        const auto owner = static_cast<size_t>(owner_[v]);
        if (owner >= owner_due_.size()) owner_due_.resize(owner + 1, 0);
        if (!owner_due_[owner]) due_owners_.push_back(owner_[v]);
        owner_due_[owner] = 1;
      }
    }
  }
  estimate_[v] = value;
}

double Slam2DDriver::Drift(const RawLeaf& raw, const std::vector<double>& from) const {
  double drift = 0.0;
  for (size_t i = 0; i < raw.variables.size(); ++i) {
    drift = std::max(drift, std::abs(estimate_[static_cast<size_t>(raw.variables[i])] - from[i]));
  }
  return drift;
}

double Slam2DDriver::LinearizationError(int leaf_id, const RawLeaf& raw) const {
  // The frozen rows are A x - b = r(x0) + J (x - x0); rows rebuilt at x give r(x) = A' x - b' (linearize.h).
  const TreemapLeaf& frozen = treemap_.leaf(leaf_id);
  const TreemapLeaf now = Linearize(raw);
  if (now.variables != frozen.variables || now.a.rows() != frozen.a.rows()) {
    throw std::logic_error("Slam2DDriver: leaf " + std::to_string(leaf_id) + " no longer matches its rows");
  }
  Eigen::VectorXd x(static_cast<Eigen::Index>(now.variables.size()));
  for (size_t i = 0; i < now.variables.size(); ++i) {
    x[static_cast<Eigen::Index>(i)] = estimate_[static_cast<size_t>(now.variables[i])];
  }
  return ((now.a - frozen.a) * x - (now.b - frozen.b)).squaredNorm();
}

double Slam2DDriver::LinearizationError(int leaf_id) const {
  const auto it = raw_.find(leaf_id);
  if (it == raw_.end() || !treemap_.HasLeaf(leaf_id)) {
    throw std::out_of_range("Slam2DDriver: no held measurements for leaf " + std::to_string(leaf_id));
  }
  return LinearizationError(leaf_id, it->second);
}

void Slam2DDriver::ExamineDrift(int id, RawLeaf* raw, std::vector<std::pair<double, int>>* drifted) {
  if (raw->examined == round_ || !treemap_.HasLeaf(id)) return;
  raw->examined = round_;
  ++counts_.drift_checks;
  const size_t before = drifted->size();
  ExamineLeaf(id, raw, drifted);
  if (drifted->size() > before) raw->margin = std::numeric_limits<double>::infinity();  // until relinearised
}

void Slam2DDriver::ExamineLeaf(int id, RawLeaf* raw, std::vector<std::pair<double, int>>* drifted) {
  const double threshold = options_.relinearize_threshold;
  if (options_.relinearize_error <= 0) {
    const double drift = Drift(*raw, raw->point);
    if (drift > threshold) {
      drifted->emplace_back(drift, id);
    } else {
      SetMargin(raw, threshold - drift);
    }
    return;
  }
  // Past relinearize_max_drift from the linearisation point the leaf goes first, whatever its error.
  double point_margin = std::numeric_limits<double>::infinity();
  if (const double max_drift = options_.relinearize_max_drift; max_drift > 0) {
    const double drift = Drift(*raw, raw->point);
    if (drift > max_drift) {
      drifted->emplace_back(std::numeric_limits<double>::max(), id);
      return;
    }
    point_margin = max_drift - drift;
  }
  // The error is checked once the variables moved more than relinearize_threshold since its last check
  // (any move when 0); unmoved, the rows are still those of the last check.
  if (const double moved = Drift(*raw, raw->checked); !(moved > threshold)) {
    SetMargin(raw, std::min(threshold - moved, point_margin));
    return;
  }
  if (const double error = LinearizationError(id, *raw); error > options_.relinearize_error) {
    drifted->emplace_back(error, id);
    return;
  }
  for (size_t i = 0; i < raw->variables.size(); ++i) {
    raw->checked[i] = estimate_[static_cast<size_t>(raw->variables[i])];
  }
  SetMargin(raw, std::min(threshold, point_margin));
}

// Examines the owner's held leaves not yet examined this round, then sets the exact trigger of each of the
// owner's variables from the leaves using it.
void Slam2DDriver::ExamineOwner(int owner, std::vector<std::pair<double, int>>* drifted) {
  if (owner >= static_cast<int>(owner_leaves_.size())) return;
  const int first = IsPoseOwner(owner) ? pose_var_[owner / 2] : landmark_var_[owner / 2];
  const int count = IsPoseOwner(owner) ? 3 : 2;
  double trigger[3] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
                       std::numeric_limits<double>::infinity()};
  std::vector<int>& leaves = owner_leaves_[static_cast<size_t>(owner)];
  std::erase_if(leaves, [&](int id) {
    const auto it = raw_.find(id);
    if (it == raw_.end()) return true;
    RawLeaf& raw = it->second;
    ExamineDrift(id, &raw, drifted);
    for (int k = 0; k < count; ++k) {
      const auto at = std::find(raw.variables.begin(), raw.variables.end(), first + k);
      if (at == raw.variables.end()) continue;
      const double t = raw.moved_at[static_cast<size_t>(at - raw.variables.begin())] + raw.margin;
      trigger[k] = std::min(trigger[k], t);
    }
    return false;
  });
  for (int k = 0; k < count; ++k) trigger_[static_cast<size_t>(first + k)] = trigger[k];
}

int Slam2DDriver::RelinearizeDrifted() {
  if (!options_.fluid()) return 0;
  // Candidates: the held leaves using a variable whose movement passed its trigger, and those a cap left
  // over. Every other held leaf is within its bounds (WriteEstimate). Joined leaves are skipped (they wait
  // for ForgetJoinedLeaves).
  ++round_;
  std::vector<std::pair<double, int>> drifted;  // (drift or linearisation error, leaf id)
  std::vector<int> pending;
  pending.swap(pending_);
  for (int id : pending) {
    if (const auto it = raw_.find(id); it != raw_.end()) ExamineDrift(id, &it->second, &drifted);
  }
  for (int owner : due_owners_) {
    owner_due_[static_cast<size_t>(owner)] = 0;
    ExamineOwner(owner, &drifted);
  }
  due_owners_.clear();
  const auto cap = static_cast<size_t>(options_.relinearize_max_leaves);
  if (cap > 0 && drifted.size() > cap) {
    std::nth_element(drifted.begin(), drifted.begin() + static_cast<long>(cap), drifted.end(),
                     [](const auto& a, const auto& b) {  // ties: the lower leaf id first
                       return a.first != b.first ? a.first > b.first : a.second < b.second;
                     });
    for (size_t k = cap; k < drifted.size(); ++k) pending_.push_back(drifted[k].second);
    drifted.resize(cap);
  }
  std::sort(drifted.begin(), drifted.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
  for (const auto& [drift, id] : drifted) treemap_.UpdateLeaf(id, Relinearize(&raw_.at(id)));
  const int count = static_cast<int>(drifted.size());
  counts_.relinearizations += count;
  counts_.drift_relinearizations += count;
  return count;
}

}  // namespace loopbench
