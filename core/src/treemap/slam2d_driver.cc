#include "loopbench/treemap/slam2d_driver.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "loopbench/treemap/linearize.h"

namespace loopbench {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point from, Clock::time_point to) {
  return std::chrono::duration<double>(to - from).count();
}

template <typename T>
void GrowTo(std::vector<T>* v, int index, T fill) {
  if (index >= static_cast<int>(v->size())) v->resize(static_cast<size_t>(index) + 1, fill);
}

}  // namespace

bool Slam2DOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (window < 0) return fail("window must be >= 0");
  if (!(sparsification_distance >= 0.0)) return fail("sparsification_distance must be >= 0");
  if (!(relinearize_threshold >= 0.0) || !std::isfinite(relinearize_threshold)) {
    return fail("relinearize_threshold must be finite and >= 0");
  }
  if (!(relinearize_error >= 0.0) || !std::isfinite(relinearize_error)) {
    return fail("relinearize_error must be finite and >= 0");
  }
  if (!(relinearize_max_drift >= 0.0) || !std::isfinite(relinearize_max_drift)) {
    return fail("relinearize_max_drift must be finite and >= 0");
  }
  if (relinearize_max_drift > 0 && !(relinearize_error > 0)) {
    return fail("relinearize_max_drift needs relinearize_error (alone, use relinearize_threshold)");
  }
  if (relinearize_max_leaves < 0) return fail("relinearize_max_leaves must be >= 0");
  if (relinearize_rounds < 1) return fail("relinearize_rounds must be >= 1");
  if (filter_revisits && !sparsify) return fail("filter_revisits needs sparsify");
  if (settle_steps < 0) return fail("settle_steps must be >= 0");
  if (!(rotate_joined_threshold >= 0.0) || !std::isfinite(rotate_joined_threshold)) {
    return fail("rotate_joined_threshold must be finite and >= 0");
  }
  if (rotate_max_leaves < 0) return fail("rotate_max_leaves must be >= 0");
  if (rotate_checks_per_step < 0) return fail("rotate_checks_per_step must be >= 0");
  if (!first_pose_covariance.allFinite() ||
      !first_pose_covariance.isApprox(first_pose_covariance.transpose(), 1e-12) ||
      first_pose_covariance.llt().info() != Eigen::Success) {
    return fail("first_pose_covariance must be symmetric positive-definite");
  }
  return true;
}

Slam2DDriver::Slam2DDriver(const Slam2DOptions& options)
    : options_(options), treemap_([this] {
        TreemapOptions backend = options_.backend;
        backend.optimize = false;  // Step() calls Optimize() itself, inside the timed bookkeeping
        backend.sparsification = nullptr;
        // Joins drop nothing when no pose may go, and a joined leaf can no longer be relinearised.
        backend.join = backend.join && options_.marginalize_poses;
        if (options_.sparsify) {
          backend.sparsification = [this](Treemap&, const std::vector<int>& candidates) {
            OnSparsificationCandidates(candidates);
          };
        }
        return backend;
      }()) {
  if (std::string why; !options_.IsValid(&why)) throw std::invalid_argument("Slam2DDriver: " + why);
  prior_information_ = options_.first_pose_covariance.inverse();
}

void Slam2DDriver::CheckStep(const loopbench::Step& step) const {
  const std::string where = "Slam2DDriver::Step (pose " + std::to_string(step.pose) + "): ";
  if (step.pose < 0) throw std::invalid_argument(where + "negative pose id");
  if (HasPose(step.pose)) throw std::invalid_argument(where + "the pose is not new");
  if (counts_.steps == 0 && !step.links.empty()) {
    throw std::invalid_argument(where + "the first step has no earlier pose to link to");
  }
  if (counts_.steps > 0 && step.links.empty()) {
    throw std::invalid_argument(where + "no link to an earlier pose");
  }
  for (const PoseEdge& link : step.links) {
    if ((link.from == step.pose) == (link.to == step.pose)) {
      throw std::invalid_argument(where + "a link must join the new pose to an earlier one");
    }
    const int other = link.from == step.pose ? link.to : link.from;
    if (!HasPose(other)) throw std::invalid_argument(where + "link to unknown pose " + std::to_string(other));
    if (PoseDropped(other)) {
      throw std::invalid_argument(where + "link to pose " + std::to_string(other) +
                                  ", which has been marginalised or sparsified (marginalize_poses?)");
    }
  }
  for (const Observation& obs : step.observations) {
    if (obs.point < 0) throw std::invalid_argument(where + "negative landmark id");
  }
}

void Slam2DDriver::Reserve(int poses, int landmarks) {
  if (poses < 0 || landmarks < 0) throw std::invalid_argument("Slam2DDriver: Reserve of a negative count");
  const auto p = static_cast<size_t>(poses), l = static_cast<size_t>(landmarks);
  const size_t variables = 3 * p + 2 * l;
  pose_var_.reserve(p);
  path_.reserve(p);
  landmark_var_.reserve(l);
  owner_.reserve(variables);
  estimate_.reserve(variables);
  if (options_.rotate_joined_threshold > 0) fresh_.reserve(variables);
  // A leaf per step, and each join makes one more.
  treemap_.Reserve(static_cast<int>(variables), 2 * poses + 16);
}

int Slam2DDriver::NewVariables(int count, int owner, int level) {
  const int base = next_var_;
  next_var_ += count;
  estimate_.resize(static_cast<size_t>(next_var_), std::numeric_limits<double>::quiet_NaN());
  owner_.resize(static_cast<size_t>(next_var_), owner);
  if (options_.rotate_joined_threshold > 0) fresh_.resize(static_cast<size_t>(next_var_), counts_.steps);
  if (options_.fluid()) {
    moved_.resize(static_cast<size_t>(next_var_), 0.0);
    trigger_.resize(static_cast<size_t>(next_var_), std::numeric_limits<double>::infinity());
  }
  std::vector<int>& level_vars = level_vars_[level];
  for (int v = base; v < next_var_; ++v) level_vars.push_back(v);
  return base;
}

const Slam2DStepRecord& Slam2DDriver::Step(const loopbench::Step& step) {
  CheckStep(step);
  const Clock::time_point t0 = Clock::now();
  const TreemapWork work0 = treemap_.work();
  const int pv = NewVariables(3, 2 * step.pose, step.level);
  GrowTo(&pose_var_, step.pose, -1);
  GrowTo(&path_, step.pose, 0.0);
  pose_var_[step.pose] = pv;

  // First linearisation point of the new pose: an earlier pose's estimate composed with the link, preferring
  // the link to the previous step's pose (the odometry).
  SE2 x = step.first_pose;
  if (!step.links.empty()) {
    size_t use = 0;
    for (size_t k = 0; k < step.links.size(); ++k) {
      const PoseEdge& link = step.links[k];
      if (link.from == last_pose_ || link.to == last_pose_) {
        use = k;
        break;
      }
    }
    const PoseEdge& link = step.links[use];
    const bool forward = link.to == step.pose;  // z ~ X_other^-1 X_new
    const int other = forward ? link.from : link.to;
    x = PoseAt(other) * (forward ? link.measurement : Inverse(link.measurement));
    path_[step.pose] = path_[other] + link.measurement.translation().norm();
  }
  estimate_[pv] = x.x();
  estimate_[pv + 1] = x.y();
  estimate_[pv + 2] = x.theta();
  for (const Observation& obs : step.observations) {
    if (HasLandmark(obs.point)) continue;
    const int lv = NewVariables(2, 2 * obs.point + 1, step.level);
    GrowTo(&landmark_var_, obs.point, -1);
    landmark_var_[obs.point] = lv;
    if (options_.filter_revisits) unsettled_.emplace_back(counts_.steps, lv);
    const Vector2 l = TransformPoint(x, obs.measurement);  // the measured relative position (§4)
    estimate_[lv] = l.x();
    estimate_[lv + 1] = l.y();
  }

  const bool gauge = counts_.steps == 0;
  // With rotation the prior gets a leaf that is never integrable. A first step that measures nothing would
  // leave its own leaf empty: its leaf, the prior alone, is then that leaf.
  const bool rotating = options_.rotate_joined_threshold > 0;
  if (gauge && rotating && !step.observations.empty()) gauge_leaf_ = AddGaugeLeaf(pv, x, step.first_pose);
  const bool prior_here = gauge && gauge_leaf_ < 0;
  RawLeaf raw{step.pose, prior_here, step.first_pose, step.links, step.observations, {}, {}, {}, {}, 0.0};
  if (options_.filter_revisits && !gauge) {
    SettleLandmarks();
    FilterRevisit(&raw);
  }
  const bool gauge_here = prior_here && rotating;
  const int id = treemap_.AddLeaf(Relinearize(&raw), options_.window == 0 && !gauge_here);
  if (gauge_here) gauge_leaf_ = id;
  if (options_.fluid() && (options_.window > 0 || options_.keep_measurements)) {
    for (int v : raw.variables) {
      const int owner = owner_[static_cast<size_t>(v)];
      GrowTo(&owner_leaves_, owner, std::vector<int>{});
      std::vector<int>& leaves = owner_leaves_[static_cast<size_t>(owner)];
      if (leaves.empty() || leaves.back() != id) leaves.push_back(id);
    }
  }
  if (options_.window > 0 || options_.keep_measurements) raw_.emplace(id, std::move(raw));
  if (options_.window > 0) window_.push_back(id);
  while (static_cast<int>(window_.size()) > options_.window) {
    if (window_.front() != gauge_leaf_) treemap_.SetIntegrable(window_.front(), true);
    if (!options_.keep_measurements) raw_.erase(window_.front());
    window_.pop_front();
  }
  // The previous pose may go once the new leaf links to it; the new pose may not yet: with window 0 its only
  // leaf is integrable, and a join would drop it before the next step links to it.
  if (options_.marginalize_poses && last_pose_ >= 0) {
    for (int k = 0; k < 3; ++k) treemap_.SetMarginalizable(pose_var_[last_pose_] + k);
  }
  last_pose_ = step.pose;
  ++counts_.steps;
  ++counts_.poses;
  counts_.links += static_cast<int>(step.links.size());
  counts_.observations += static_cast<int>(step.observations.size());
  if (options_.optimize) treemap_.Optimize();
  const Clock::time_point t1 = Clock::now();

  for (int leaf_id : window_) {
    if (leaf_id == id) continue;
    treemap_.UpdateLeaf(leaf_id, Relinearize(&raw_.at(leaf_id)));
    ++counts_.relinearizations;
  }
  int fitted = 0;
  const int rotated = options_.rotate_joined_threshold > 0 ? RotateJoinedLeaves(&fitted) : 0;
  const int drifted = options_.fluid() ? RelinearizeDrifted() : 0;
  const Clock::time_point t2 = Clock::now();
  treemap_.Update();
  const Clock::time_point t3 = Clock::now();
  int estimated = StepEstimate(step.level);
  const Clock::time_point t4 = Clock::now();
  // relinearize_rounds: more rounds at the new estimate until one relinearises nothing; their parts add to
  // the step's.
  int drifted_total = drifted;
  double more_relinearize = 0, more_update = 0, more_estimate = 0;
  for (int round = 1; options_.fluid() && round < options_.relinearize_rounds; ++round) {
    const Clock::time_point r0 = Clock::now();
    const int more = RelinearizeDrifted();
    more_relinearize += Seconds(r0, Clock::now());
    if (more == 0) break;
    drifted_total += more;
    const Clock::time_point r1 = Clock::now();
    treemap_.Update();
    const Clock::time_point r2 = Clock::now();
    estimated = StepEstimate(step.level);
    more_update += Seconds(r1, r2);
    more_estimate += Seconds(r2, Clock::now());
  }

  if (raw_.size() > 2 * static_cast<size_t>(treemap_.leaf_count()) + 16) ForgetJoinedLeaves();
  Slam2DStepRecord& record = last_;
  record = Slam2DStepRecord{};
  record.step = counts_.steps - 1;
  record.pose = step.pose;
  record.level = step.level;
  record.leaves = treemap_.leaf_count();
  record.estimated_variables = estimated;
  record.drift_relinearized = drifted_total;
  record.rotated_leaves = rotated;
  record.rotation_fits = fitted;
  record.bookkeeping_seconds = Seconds(t0, t1);
  record.relinearize_seconds = Seconds(t1, t2) + more_relinearize;
  record.update_seconds = Seconds(t2, t3) + more_update;
  record.estimate_seconds = Seconds(t3, t4) + more_estimate;
  record.work = treemap_.work().Since(work0);
  if (options_.record_tree_stats) {
    const TreemapStats s = treemap_.stats();
    record.height = s.height;
    record.largest_node = s.largest_node;
    record.memory_bytes = s.memory_bytes;
    record.worst_case_cost = s.worst_case_cost;
  }
  if (options_.keep_trace) trace_.push_back(record);
  return record;
}

SE2 Slam2DDriver::PoseAt(int pose) const {
  const int v = pose_var_[pose];
  return SE2(estimate_[v], estimate_[v + 1], estimate_[v + 2]);
}

Vector2 Slam2DDriver::LandmarkAt(int landmark) const {
  const int v = landmark_var_[landmark];
  return Vector2(estimate_[v], estimate_[v + 1]);
}

TreemapLeaf Slam2DDriver::Linearize(const RawLeaf& raw) const {
  LeafBuilder builder;
  const int pv = pose_var_[raw.pose];
  const SE2 x = PoseAt(raw.pose);
  if (raw.has_prior)
    builder.Add({pv, pv + 1, pv + 2}, LinearizePosePrior(x, raw.prior_mean, prior_information_));
  for (const PoseEdge& link : raw.links) {
    const int fv = pose_var_[link.from], tv = pose_var_[link.to];
    builder.Add({fv, fv + 1, fv + 2, tv, tv + 1, tv + 2},
                LinearizePoseEdge(PoseAt(link.from), PoseAt(link.to), link.measurement, link.information));
  }
  for (const Observation& obs : raw.observations) {
    const int lv = landmark_var_[obs.point];
    builder.Add({pv, pv + 1, pv + 2, lv, lv + 1},
                LinearizeObservation(x, LandmarkAt(obs.point), obs.measurement, obs.information));
  }
  return builder.Build();
}

TreemapLeaf Slam2DDriver::Relinearize(RawLeaf* raw) {
  TreemapLeaf leaf = Linearize(*raw);
  if (options_.fluid()) {
    raw->variables = leaf.variables;
    raw->point.resize(leaf.variables.size());
    for (size_t i = 0; i < leaf.variables.size(); ++i) {
      raw->point[i] = estimate_[static_cast<size_t>(leaf.variables[i])];
    }
    if (options_.relinearize_error > 0) raw->checked = raw->point;
    const double max_drift = options_.relinearize_max_drift;
    const double threshold = options_.relinearize_threshold;
    SetMargin(raw,
              options_.relinearize_error > 0 && max_drift > 0 ? std::min(threshold, max_drift) : threshold);
  }
  return leaf;
}

std::vector<int> Slam2DDriver::WindowVariables() const {
  std::vector<int> vars;
  for (int leaf_id : window_) {
    const std::vector<int>& v = treemap_.LeafVariables(leaf_id);
    vars.insert(vars.end(), v.begin(), v.end());
  }
  return vars;
}

const std::vector<int>& Slam2DDriver::LiveLevelVariables(int level) {
  static const std::vector<int> kNone;
  const auto it = level_vars_.find(level);
  if (it == level_vars_.end()) return kNone;
  std::vector<int>& vars = it->second;
  std::erase_if(vars, [&](int v) { return treemap_.UseCount(v) == 0; });  // dropped poses
  return vars;
}

int Slam2DDriver::EstimateVariables(std::vector<int> variables) {
  std::sort(variables.begin(), variables.end());
  variables.erase(std::unique(variables.begin(), variables.end()), variables.end());
  std::erase_if(variables, [&](int v) { return treemap_.UseCount(v) == 0; });
  const int count = WriteEstimates(variables);
  MarkFresh(variables);
  return count;
}

int Slam2DDriver::WriteEstimates(const std::vector<int>& variables) {
  // In place unless the fluid policy notes each variable's movement: the tree then needs no scratch array
  // over every variable id ever used (at the million loop's end, 13 M ids).
  if (!options_.fluid()) return treemap_.EstimateInto(variables, estimate_);
  const std::vector<double> values = treemap_.Estimate(variables);
  for (size_t i = 0; i < variables.size(); ++i) WriteEstimate(variables[i], values[i]);
  return static_cast<int>(values.size());
}

int Slam2DDriver::StepEstimate(int level) {
  if (options_.step_estimate == Slam2DOptions::StepEstimate::kLevel && level_vars_.size() <= 1) {
    return EstimateAll();
  }
  std::vector<int> vars = WindowVariables();
  if (options_.step_estimate == Slam2DOptions::StepEstimate::kLevel) {
    // The level's list is sorted (ids only grow) and pruned: merge the few window ids into it rather than
    // sorting thousands of ids every step.
    std::sort(vars.begin(), vars.end());
    std::erase_if(vars, [&](int v) { return treemap_.UseCount(v) == 0; });
    const std::vector<int>& level_vars = LiveLevelVariables(level);
    std::vector<int> merged;
    merged.reserve(level_vars.size() + vars.size());
    std::set_union(level_vars.begin(), level_vars.end(), vars.begin(), vars.end(),
                   std::back_inserter(merged));
    const int count = WriteEstimates(merged);
    MarkFresh(merged);
    return count;
  }
  return EstimateVariables(std::move(vars));
}

int Slam2DDriver::EstimateAll() {
  int count = 0;
  if (!options_.fluid()) {  // in place: a dropped variable keeps the last estimate seen
    count = treemap_.EstimateInto(estimate_);
  } else {  // WriteEstimate notes each variable's movement from its last estimate
    const Eigen::VectorXd x = treemap_.Estimate();
    for (Eigen::Index v = 0; v < x.size(); ++v) {
      if (std::isnan(x[v])) continue;  // dropped: keep the last estimate seen
      WriteEstimate(static_cast<int>(v), x[v]);
      ++count;
    }
  }
  if (options_.rotate_joined_threshold > 0) std::fill(fresh_.begin(), fresh_.end(), counts_.steps);
  return count;
}

void Slam2DDriver::EstimateLevel(int level) { EstimateVariables(LiveLevelVariables(level)); }

int Slam2DDriver::RelinearizeAll() {
  ForgetJoinedLeaves();
  std::vector<int> ids;
  ids.reserve(raw_.size());
  for (const auto& entry : raw_) ids.push_back(entry.first);
  std::sort(ids.begin(), ids.end());
  for (int id : ids) treemap_.UpdateLeaf(id, Relinearize(&raw_.at(id)));
  counts_.relinearizations += static_cast<std::int64_t>(ids.size());
  return static_cast<int>(ids.size());
}

void Slam2DDriver::ForgetJoinedLeaves() {
  std::erase_if(raw_, [&](const auto& entry) { return !treemap_.HasLeaf(entry.first); });
}

std::vector<int> Slam2DDriver::LandmarksOf(int leaf_id) const {
  std::vector<int> landmarks;
  for (int v : treemap_.LeafVariables(leaf_id)) {
    if (!IsPoseOwner(owner_[v])) landmarks.push_back(owner_[v] / 2);
  }
  std::sort(landmarks.begin(), landmarks.end());
  landmarks.erase(std::unique(landmarks.begin(), landmarks.end()), landmarks.end());
  return landmarks;
}

bool Slam2DDriver::CanSparsify(int pose) const {
  if (!HasPose(pose) || PoseDropped(pose) || last_pose_ < 0) return false;
  if (path_[last_pose_] - path_[pose] < options_.sparsification_distance) return false;
  const std::vector<int> leaves = treemap_.LeavesUsing(pose_var_[pose]);
  for (int id : leaves) {
    if (std::find(window_.begin(), window_.end(), id) != window_.end()) return false;
  }
  std::vector<std::vector<int>> landmarks;
  for (int id : leaves) landmarks.push_back(LandmarksOf(id));
  for (size_t i = 0; i < landmarks.size(); ++i) {
    for (size_t j = i + 1; j < landmarks.size(); ++j) {
      std::vector<int> shared;
      std::set_intersection(landmarks[i].begin(), landmarks[i].end(), landmarks[j].begin(),
                            landmarks[j].end(), std::back_inserter(shared));
      if (shared.size() < 2) return false;
    }
  }
  return !leaves.empty();
}

// Called by the backend at the end of Optimize() (TreemapOptions::sparsification, §1.10).
void Slam2DDriver::OnSparsificationCandidates(const std::vector<int>& candidates) {
  std::vector<int> poses;
  for (int v : candidates) {
    if (v >= 0 && v < next_var_ && IsPoseOwner(owner_[v])) poses.push_back(owner_[v] / 2);
  }
  std::sort(poses.begin(), poses.end());
  poses.erase(std::unique(poses.begin(), poses.end()), poses.end());
  // One pose at a time: sparsifying one joins its leaves, which changes the leaves the next one sees.
  for (int pose : poses) {
    if (!CanSparsify(pose)) continue;
    const int v = pose_var_[pose];
    const std::vector<int> leaves = treemap_.LeavesUsing(v);
    if (!treemap_.SparsifyOut({v, v + 1, v + 2})) continue;
    for (int id : leaves) raw_.erase(id);
    ++counts_.sparsified_poses;
  }
}

bool Slam2DDriver::HasPose(int pose) const {
  return pose >= 0 && pose < static_cast<int>(pose_var_.size()) && pose_var_[pose] >= 0;
}

bool Slam2DDriver::PoseDropped(int pose) const {
  return HasPose(pose) && treemap_.UseCount(pose_var_[pose]) == 0;
}

SE2 Slam2DDriver::PoseEstimate(int pose) const {
  if (!HasPose(pose)) throw std::out_of_range("Slam2DDriver: unknown pose " + std::to_string(pose));
  return PoseAt(pose);
}

bool Slam2DDriver::HasLandmark(int landmark) const {
  return landmark >= 0 && landmark < static_cast<int>(landmark_var_.size()) && landmark_var_[landmark] >= 0;
}

Vector2 Slam2DDriver::LandmarkEstimate(int landmark) const {
  if (!HasLandmark(landmark))
    throw std::out_of_range("Slam2DDriver: unknown landmark " + std::to_string(landmark));
  return LandmarkAt(landmark);
}

int Slam2DDriver::PoseVariable(int pose) const { return HasPose(pose) ? pose_var_[pose] : -1; }
int Slam2DDriver::LandmarkVariable(int landmark) const {
  return HasLandmark(landmark) ? landmark_var_[landmark] : -1;
}

double Slam2DDriver::PathLength(int pose) const {
  if (!HasPose(pose)) throw std::out_of_range("Slam2DDriver: unknown pose " + std::to_string(pose));
  return path_[pose];
}

std::vector<TreemapLeaf> Slam2DDriver::Leaves() const {
  std::vector<TreemapLeaf> leaves;
  for (int id : treemap_.LeafIds()) leaves.push_back(treemap_.leaf(id));
  return leaves;
}

Slam2DStats Slam2DDriver::stats() const {
  Slam2DStats s = counts_;
  s.landmarks = 0;
  for (int v : landmark_var_) s.landmarks += v >= 0 ? 1 : 0;
  for (int pose = 0; pose < static_cast<int>(pose_var_.size()); ++pose) s.dropped_poses += PoseDropped(pose);
  s.backend = treemap_.stats();
  return s;
}

}  // namespace loopbench
