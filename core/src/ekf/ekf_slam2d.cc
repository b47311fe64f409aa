#include "loopbench/ekf/ekf_slam2d.h"

#include <Eigen/Cholesky>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "ekf/ekf_common.h"
#include "loopbench/model/invalid.h"
#include "loopbench/model/residuals.h"
#include "loopbench/report/json_fields.h"

namespace loopbench {


bool EkfOptions::IsValid(std::string* error) const {
  if (!first_pose_covariance.allFinite() ||
      !first_pose_covariance.isApprox(first_pose_covariance.transpose()))
    return Invalid(error, "first_pose_covariance must be finite and symmetric");
  if (first_pose_covariance.ldlt().vectorD().minCoeff() < 0)
    return Invalid(error, "first_pose_covariance must be positive semi-definite");
  if (reserve_landmarks < 0) return Invalid(error, "reserve_landmarks must be >= 0");
  if (!(growth_factor >= 1.0)) return Invalid(error, "growth_factor must be >= 1");
  return true;
}

EkfSlam2D::EkfSlam2D(const EkfOptions& options, const SE2& first_pose)
    : LandmarkFilter("EkfSlam2D", "EKF", options.joint_update),
      options_(ekf_internal::Validated(options, "EkfOptions")) {
  ekf_internal::StartStorage(options, first_pose, /*zero=*/false, &mean_, &cov_, &summary_);
  summary_.state_dimension = state_dimension();
  summary_.covariance_bytes = sizeof(double) * 9;
}

void EkfSlam2D::Reserve(int dimension) {
  ekf_internal::GrowStorage(dimension, state_dimension(), options_.growth_factor, /*zero=*/false, &mean_,
                            &cov_, &summary_);
}

void EkfSlam2D::PredictPose(const Vector3& mean, const Matrix3& F, const Matrix3& Q) {
  mean_.head<3>() = mean;
  const int n = state_dimension();
  ekf_internal::PredictCovariance(F, Q, cov_.topLeftCorner(n, n));
  ++summary_.predictions;
}

void EkfSlam2D::AugmentLandmark(int id, const Vector2& mean, const Matrix23& G_r, const Matrix2& noise) {
  CheckNewLandmark(id);
  const int l = state_dimension();
  Reserve(l + 2);
  mean_.segment<2>(l) = mean;
  ekf_internal::AugmentCovariance(G_r, noise, cov_.topLeftCorner(l + 2, l + 2));
  AppendLandmark(id);
  const int n = state_dimension();
  ++summary_.augmentations;
  summary_.landmarks = static_cast<int>(landmark_ids().size());
  summary_.state_dimension = n;
  summary_.covariance_bytes = sizeof(double) * static_cast<std::size_t>(n) * static_cast<std::size_t>(n);
}

void EkfSlam2D::Update(const std::vector<EkfUpdateBlock>& blocks) {
  if (blocks.empty()) return;
  std::vector<int> at(blocks.size());
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    at[i] = StateIndex(blocks[i].landmark);
    if (at[i] < 0) throw std::invalid_argument("EkfSlam2D: update of an unknown landmark");
  }
  const int n = state_dimension();
  const ekf_internal::KalmanGain gain = ekf_internal::GainOf(blocks, at, cov_.topLeftCorner(n, n), who());
  ekf_internal::ApplyGain(gain, mean_.head(n), cov_.topLeftCorner(n, n));
  summary_.floored_blocks += gain.floored_blocks;
  ++summary_.updates;
  summary_.update_rows += 2 * static_cast<std::int64_t>(blocks.size());
}

Vector2 EkfSlam2D::Landmark(int id) const {
  const int i = StateIndex(id);
  if (i < 0) throw std::out_of_range("EkfSlam2D: unknown landmark " + std::to_string(id));
  return mean_.segment<2>(i);
}

LOOPBENCH_JSON_FIELDS(EkfOptions, reserve_landmarks, growth_factor, joint_update)

nlohmann::json ToJson(const EkfOptions& o) {
  nlohmann::json p = nlohmann::json::array();
  for (int r = 0; r < 3; ++r)
    p.push_back(
        {o.first_pose_covariance(r, 0), o.first_pose_covariance(r, 1), o.first_pose_covariance(r, 2)});
  nlohmann::json j = o;
  j["first_pose_covariance"] = p;
  return j;
}

LOOPBENCH_JSON_FIELDS(EkfSummary, predictions, augmentations, updates, update_rows, floored_blocks,
                      reallocations, landmarks, state_dimension, covariance_bytes, allocated_bytes,
                      peak_allocated_bytes)

nlohmann::json ToJson(const EkfSummary& s) { return s; }

}  // namespace loopbench
