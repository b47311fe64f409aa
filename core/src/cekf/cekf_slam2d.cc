// CekfSlam2D's local filter: options, the area's prediction, augmentation and Kalman update (the EKF's,
// ekf/ekf_common.h, on the area, plus the auxiliary phi, psi, beta), the nonlinear steps and the
// accessors. The area rule and the compressed global update are in cekf_area.cc.

#include "loopbench/cekf/cekf_slam2d.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "ekf/ekf_common.h"
#include "loopbench/model/invalid.h"
#include "loopbench/report/json_fields.h"

namespace loopbench {

bool CekfOptions::IsValid(std::string* error) const {
  if (!EkfOptions::IsValid(error)) return false;
  if (max_area_landmarks < 0) return Invalid(error, "max_area_landmarks must be >= 0");
  if (keep_recent_steps < 0) return Invalid(error, "keep_recent_steps must be >= 0");
  return true;
}

CekfSlam2D::CekfSlam2D(const CekfOptions& options, const SE2& first_pose)
    : LandmarkFilter("CekfSlam2D", "CEKF", options.joint_update),
      options_(ekf_internal::Validated(options, "CekfOptions")) {
  ekf_internal::StartStorage(options, first_pose, /*zero=*/true, &mean_, &cov_, &summary_);
  StartArea({});
}

void CekfSlam2D::PredictPose(const Vector3& mean, const Matrix3& F, const Matrix3& Q) {
  xa_.head<3>() = mean;
  ekf_internal::PredictCovariance(F, Q, Paa_);
  // P_rB = F P_rB: the robot's rows of phi.
  phi_.topRows<3>() = (F * phi_.topRows<3>()).eval();
  pending_ = true;
  ++summary_.predictions;
}

void CekfSlam2D::AugmentLandmark(int id, const Vector2& mean, const Matrix23& G_r, const Matrix2& noise) {
  CheckNewLandmark(id);
  const int n = state_dimension();
  Reserve(n + 2);
  const Eigen::Index k = Paa_.rows();
  Paa_.conservativeResize(k + 2, k + 2);
  xa_.conservativeResize(k + 2);
  xa_.segment<2>(k) = mean;
  ekf_internal::AugmentCovariance(G_r, noise, Paa_);
  // P_lB = G_r P_rB: the new rows of phi.
  phi_.conservativeResize(k + 2, Eigen::NoChange);
  phi_.middleRows<2>(k) = G_r * phi_.topRows<3>();
  const std::size_t j = static_cast<std::size_t>(id);
  if (j >= local_.size()) {
    local_.resize(j + 1, -1);
    last_seen_.resize(j + 1, -1);
  }
  local_[j] = static_cast<int>(k);
  area_.push_back(n);
  area_.push_back(n + 1);
  AppendLandmark(id);
  pending_ = true;
  ++summary_.augmentations;
  UpdateCounters();
}

void CekfSlam2D::Update(const std::vector<EkfUpdateBlock>& blocks) {
  if (blocks.empty()) return;
  std::vector<int> needed;
  for (const EkfUpdateBlock& b : blocks) {
    if (!HasLandmark(b.landmark)) throw std::invalid_argument("CekfSlam2D: update of an unknown landmark");
    if (!IsActive(b.landmark)) needed.push_back(b.landmark);
  }
  if (!needed.empty()) {
    std::vector<int> area = area_landmarks();
    area.insert(area.end(), needed.begin(), needed.end());
    SwitchArea(area);
  }
  const int q = static_cast<int>(blocks.size());
  std::vector<int> local(blocks.size());
  Eigen::MatrixXd HPhi(2 * q, phi_.cols());
  for (int i = 0; i < q; ++i) {
    const EkfUpdateBlock& b = blocks[static_cast<std::size_t>(i)];
    const int at = local[static_cast<std::size_t>(i)] = local_[static_cast<std::size_t>(b.landmark)];
    HPhi.middleRows<2>(2 * i).noalias() = b.H_r * phi_.topRows<3>();
    HPhi.middleRows<2>(2 * i).noalias() += b.H_l * phi_.middleRows<2>(at);
  }
  const ekf_internal::KalmanGain gain = ekf_internal::GainOf(blocks, local, Paa_, who());
  // As the EKF's (W = P H^T L^-T, v = L^-1 y), and V = L^-1 H phi for the auxiliaries:
  // beta += (H phi)^T S^-1 y = V^T v, psi += (H phi)^T S^-1 H phi = V^T V, phi -= K H phi = W V.
  const Eigen::MatrixXd V = gain.llt.matrixL().solve(HPhi);
  beta_.noalias() += V.transpose() * gain.v;
  psi_.noalias() += V.transpose() * V;
  phi_.noalias() -= gain.W * V;
  ekf_internal::ApplyGain(gain, xa_, Paa_);
  summary_.floored_blocks += gain.floored_blocks;
  pending_ = true;
  ++summary_.updates;
  summary_.update_rows += 2 * q;
}

void CekfSlam2D::Observe(const std::vector<Observation>& observations) {
  ekf_internal::CheckLandmarkIds(observations, "CekfSlam2D");
  ++observe_calls_;
  ApplyAreaRule(observations);
  LandmarkFilter::Observe(observations);  // on the area: every known landmark observed is in it
  for (const Observation& o : observations) last_seen_[static_cast<std::size_t>(o.point)] = observe_calls_;
}

bool CekfSlam2D::IsActive(int id) const {
  return HasLandmark(id) && local_[static_cast<std::size_t>(id)] >= 0;
}

Vector2 CekfSlam2D::Landmark(int id) const {
  const int i = StateIndex(id);
  if (i < 0) throw std::out_of_range("CekfSlam2D: unknown landmark " + std::to_string(id));
  const int l = local_[static_cast<std::size_t>(id)];
  return l >= 0 ? Vector2(xa_.segment<2>(l)) : Vector2(mean_.segment<2>(i));
}

std::vector<int> CekfSlam2D::area_landmarks() const {
  std::vector<int> out;
  for (int id : landmark_ids())
    if (local_[static_cast<std::size_t>(id)] >= 0) out.push_back(id);
  return out;
}

void CekfSlam2D::UpdateCounters() {
  const auto k = static_cast<std::size_t>(Paa_.rows()), a0 = static_cast<std::size_t>(phi_.cols());
  summary_.landmarks = static_cast<int>(landmark_ids().size());
  summary_.state_dimension = state_dimension();
  summary_.area_landmarks = static_cast<int>(k - 3) / 2;
  summary_.max_area_landmarks_seen = std::max(summary_.max_area_landmarks_seen, summary_.area_landmarks);
  summary_.area_start_dimension = static_cast<int>(a0);
  summary_.covariance_bytes = sizeof(double) * static_cast<std::size_t>(state_dimension()) *
                              static_cast<std::size_t>(state_dimension());
  summary_.auxiliary_bytes = sizeof(double) * (k * k + k * a0 + a0 * a0 + a0 + k);
}

// The EKF's keys, then the CEKF's own.
LOOPBENCH_JSON_FIELDS(CekfOptions, max_area_landmarks, keep_recent_steps)
LOOPBENCH_JSON_FIELDS(CekfSummary, global_updates, switches_inactive, switches_full, area_landmarks,
                      max_area_landmarks_seen, area_start_dimension, global_update_rows, auxiliary_bytes)

nlohmann::json ToJson(const CekfOptions& o) {
  nlohmann::json j = ToJson(static_cast<const EkfOptions&>(o));
  j.update(nlohmann::json(o));
  return j;
}

nlohmann::json ToJson(const CekfSummary& s) {
  nlohmann::json j = ToJson(static_cast<const EkfSummary&>(s));
  j.update(nlohmann::json(s));
  return j;
}

}  // namespace loopbench
