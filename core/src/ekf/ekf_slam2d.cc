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

using ekf_internal::PosePrediction;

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

SE2 EkfPredictPose(const SE2& x, const SE2& odometry, Matrix3* J_new_x, Matrix3* J_new_e) {
  const SE2 next = Compose(x, odometry, J_new_x, nullptr);
  if (J_new_e) {
    // d(X' v2t(e))/de at e = 0 (Compose's J_c_b with b = identity).
    J_new_e->setIdentity();
    J_new_e->topLeftCorner<2, 2>() = next.rotation();
  }
  return next;
}

Vector2 EkfInitialLandmark(const SE2& x, const Vector2& z, Matrix23* J_l_x, Matrix2* J_l_z) {
  return TransformPoint(x, z, J_l_x, J_l_z);
}

EkfSlam2D::EkfSlam2D(const EkfOptions& options, const SE2& first_pose) : options_(options) {
  if (std::string why; !options.IsValid(&why)) throw std::invalid_argument("EkfOptions: " + why);
  Reserve(3 + 2 * options.reserve_landmarks);
  mean_.head<3>() << first_pose.x(), first_pose.y(), first_pose.theta();
  cov_.topLeftCorner<3, 3>() = options.first_pose_covariance;
  summary_.state_dimension = dim_;
  summary_.covariance_bytes = sizeof(double) * 9;
}

void EkfSlam2D::Reserve(int dimension) {
  ekf_internal::GrowStorage(dimension, dim_, options_.growth_factor, /*zero=*/false, &mean_, &cov_,
                            &summary_);
}

void EkfSlam2D::Predict(const SE2& odometry, const Matrix3& information) {
  const PosePrediction p = ekf_internal::PredictionOf(pose(), odometry, information, "EkfSlam2D");
  PredictPose(p.mean, p.F, p.Q);
}

void EkfSlam2D::PredictPose(const Vector3& mean, const Matrix3& F, const Matrix3& Q) {
  mean_.head<3>() = mean;
  ekf_internal::PredictCovariance(F, Q, cov_.topLeftCorner(dim_, dim_));
  ++summary_.predictions;
}

void EkfSlam2D::AugmentLandmark(int id, const Vector2& mean, const Matrix23& G_r, const Matrix2& noise) {
  if (id < 0) throw std::invalid_argument("EkfSlam2D: negative landmark id");
  if (HasLandmark(id)) throw std::invalid_argument("EkfSlam2D: landmark " + std::to_string(id) + " is known");
  Reserve(dim_ + 2);
  const int l = dim_;
  mean_.segment<2>(l) = mean;
  ekf_internal::AugmentCovariance(G_r, noise, cov_.topLeftCorner(dim_ + 2, dim_ + 2));
  dim_ += 2;
  if (static_cast<std::size_t>(id) >= slot_.size()) slot_.resize(static_cast<std::size_t>(id) + 1, -1);
  slot_[static_cast<std::size_t>(id)] = l;
  ids_.push_back(id);
  ++summary_.augmentations;
  summary_.landmarks = static_cast<int>(ids_.size());
  summary_.state_dimension = dim_;
  summary_.covariance_bytes =
      sizeof(double) * static_cast<std::size_t>(dim_) * static_cast<std::size_t>(dim_);
}

void EkfSlam2D::Update(const std::vector<EkfUpdateBlock>& blocks) {
  if (blocks.empty()) return;
  std::vector<int> at(blocks.size());
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    at[i] = StateIndex(blocks[i].landmark);
    if (at[i] < 0) throw std::invalid_argument("EkfSlam2D: update of an unknown landmark");
  }
  const ekf_internal::KalmanGain gain =
      ekf_internal::GainOf(blocks, at, cov_.topLeftCorner(dim_, dim_), "EkfSlam2D");
  ekf_internal::ApplyGain(gain, mean_.head(dim_), cov_.topLeftCorner(dim_, dim_));
  summary_.floored_blocks += gain.floored_blocks;
  ++summary_.updates;
  summary_.update_rows += 2 * static_cast<std::int64_t>(blocks.size());
}

void EkfSlam2D::Apply(const Step& step) {
  ekf_internal::ApplyWith(*this, step, &pose_id_, "EkfSlam2D", "EKF");
}

void EkfSlam2D::Observe(const std::vector<Observation>& observations) {
  ekf_internal::ObserveWith(*this, observations, options_.joint_update, "EkfSlam2D");
}

SE2 EkfSlam2D::pose() const { return SE2(mean_(0), mean_(1), mean_(2)); }

bool EkfSlam2D::HasLandmark(int id) const { return StateIndex(id) >= 0; }

int EkfSlam2D::StateIndex(int id) const { return ekf_internal::SlotOf(slot_, id); }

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
