// CekfSlam2D's areas: the rule that ends one, the compressed global update that writes the area's effect
// into the whole mean and covariance, and the start of the next area (docs/cekf.md).

#include <algorithm>
#include <climits>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "ekf/ekf_common.h"
#include "loopbench/cekf/cekf_slam2d.h"

namespace loopbench {

void CekfSlam2D::Reserve(int dimension) {
  // Beyond stored_dim_ nothing is written yet.
  ekf_internal::GrowStorage(dimension, stored_dim_, options_.growth_factor, /*zero=*/true, &mean_, &cov_,
                            &summary_);
}

Eigen::MatrixXd CekfSlam2D::StartRows() const {
  const Eigen::Index n = stored_dim_;
  Eigen::MatrixXd C(static_cast<Eigen::Index>(start_.size()), n);
  // Columns, which are contiguous, by symmetry.
  for (std::size_t i = 0; i < start_.size(); ++i)
    C.row(static_cast<Eigen::Index>(i)) = cov_.col(start_[i]).head(n).transpose();
  return C;
}

void CekfSlam2D::CompressMean(const Eigen::MatrixXd& C, Eigen::Ref<Eigen::VectorXd> mean) const {
  // x_B += P0_{B A0} beta (the area's own entries are then overwritten by x_A).
  if (!beta_.isZero(0)) mean.head(stored_dim_).noalias() += C.transpose() * beta_;
  for (std::size_t i = 0; i < area_.size(); ++i) mean(area_[i]) = xa_(static_cast<Eigen::Index>(i));
}

void CekfSlam2D::CompressCovariance(const Eigen::MatrixXd& C, Eigen::Ref<Eigen::MatrixXd> cov) const {
  const Eigen::Index n = stored_dim_;
  // P_BB -= P0_{B A0} psi P0_{A0 B}: the O(|A0| n^2) part. It also changes the rows and columns of A0,
  // which the next two steps overwrite.
  if (!psi_.isZero(0)) {
    const Eigen::MatrixXd M = psi_ * C;
    cov.topLeftCorner(n, n).noalias() -= C.transpose() * M;
  }
  // P_AB = phi P0_{A0 B}, for every variable of the area (the new landmarks included).
  const Eigen::MatrixXd R = phi_ * C;
  for (std::size_t i = 0; i < area_.size(); ++i) {
    const Eigen::Index a = area_[i], r = static_cast<Eigen::Index>(i);
    cov.col(a).head(n) = R.row(r).transpose();
    cov.row(a).head(n) = R.row(r);
  }
  // P_AA.
  for (std::size_t j = 0; j < area_.size(); ++j)
    for (std::size_t i = 0; i < area_.size(); ++i)
      cov(area_[i], area_[j]) = Paa_(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
}

void CekfSlam2D::StartArea(const std::vector<int>& landmarks) {
  for (int id : landmark_ids()) local_[static_cast<std::size_t>(id)] = -1;
  start_ = {0, 1, 2};
  for (int id : landmarks) {
    const std::size_t j = static_cast<std::size_t>(id);
    if (local_[j] >= 0) continue;  // named twice
    local_[j] = static_cast<int>(start_.size());
    start_.push_back(StateIndex(id));
    start_.push_back(StateIndex(id) + 1);
  }
  area_ = start_;
  const Eigen::Index a = static_cast<Eigen::Index>(start_.size());
  xa_.resize(a);
  Paa_.resize(a, a);
  for (Eigen::Index j = 0; j < a; ++j) {
    xa_(j) = mean_(start_[static_cast<std::size_t>(j)]);
    for (Eigen::Index i = 0; i < a; ++i)
      Paa_(i, j) = cov_(start_[static_cast<std::size_t>(i)], start_[static_cast<std::size_t>(j)]);
  }
  phi_ = Eigen::MatrixXd::Identity(a, a);
  psi_ = Eigen::MatrixXd::Zero(a, a);
  beta_ = Eigen::VectorXd::Zero(a);
  pending_ = false;
  UpdateCounters();
}

void CekfSlam2D::SwitchArea(const std::vector<int>& landmarks) {
  for (int id : landmarks) {
    if (!HasLandmark(id))
      throw std::invalid_argument("CekfSlam2D::SwitchArea: unknown landmark " + std::to_string(id));
  }
  if (pending_) {
    const Eigen::MatrixXd C = StartRows();
    CompressMean(C, mean_.head(state_dimension()));
    CompressCovariance(C, cov_.topLeftCorner(state_dimension(), state_dimension()));
    stored_dim_ = state_dimension();
    ++summary_.global_updates;
    summary_.global_update_rows += static_cast<std::int64_t>(start_.size());
  }
  StartArea(landmarks);
}

void CekfSlam2D::GlobalUpdate() { SwitchArea(area_landmarks()); }

bool CekfSlam2D::synchronized() const { return !pending_; }

Eigen::VectorXd CekfSlam2D::mean() const {
  Eigen::VectorXd m = mean_.head(state_dimension());
  if (pending_) CompressMean(StartRows(), m);
  return m;
}

Eigen::MatrixXd CekfSlam2D::covariance() const {
  Eigen::MatrixXd P = cov_.topLeftCorner(state_dimension(), state_dimension());
  if (pending_) CompressCovariance(StartRows(), P);
  return P;
}

void CekfSlam2D::ApplyAreaRule(const std::vector<Observation>& observations) {
  std::vector<int> seen, fresh;  // known landmarks this call sees; new ones
  bool outside = false;
  for (const Observation& o : observations) {
    std::vector<int>& list = HasLandmark(o.point) ? seen : fresh;
    if (std::find(list.begin(), list.end(), o.point) != list.end()) continue;
    list.push_back(o.point);
    if (HasLandmark(o.point) && !IsActive(o.point)) outside = true;
  }
  const int cap = options_.max_area_landmarks;
  const int area = summary_.area_landmarks, n_seen = static_cast<int>(seen.size());
  const int n_fresh = static_cast<int>(fresh.size());
  // Full: the new landmarks would not fit, and a new area could drop some of the old ones.
  const bool full = cap > 0 && area + n_fresh > cap && area > n_seen;
  if (!outside && !full) return;
  ++(outside ? summary_.switches_inactive : summary_.switches_full);
  SwitchArea(RecentLandmarks(seen, cap > 0 ? std::max(cap - n_fresh, n_seen) : INT_MAX));
}

std::vector<int> CekfSlam2D::RecentLandmarks(const std::vector<int>& must, int cap) const {
  std::vector<int> out = must;
  if (static_cast<int>(out.size()) >= cap) return out;
  const int window = options_.keep_recent_steps;
  std::vector<std::pair<int, int>> candidates;  // (-last seen, id): most recent first
  for (int id : landmark_ids()) {
    const int last = last_seen_[static_cast<std::size_t>(id)];
    const bool keep = window > 0 ? last >= observe_calls_ - window : IsActive(id);
    if (keep && std::find(must.begin(), must.end(), id) == must.end()) candidates.push_back({-last, id});
  }
  std::sort(candidates.begin(), candidates.end());
  for (const auto& [unused, id] : candidates) {
    if (static_cast<int>(out.size()) >= cap) break;
    out.push_back(id);
  }
  return out;
}

}  // namespace loopbench
