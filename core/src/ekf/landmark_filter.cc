#include "loopbench/ekf/landmark_filter.h"

#include <stdexcept>
#include <string>

#include "ekf/ekf_common.h"
#include "loopbench/model/residuals.h"

namespace loopbench {
namespace {

// The observation of a known landmark at the current mean as a linear block: innovation z - h(mean) = -e
// (residuals.h), H = J_e.
EkfUpdateBlock ObservationBlock(const SE2& pose, const Vector2& landmark, const Observation& o,
                                const Matrix2& covariance) {
  EkfUpdateBlock b;
  b.landmark = o.point;
  b.innovation = -ObservationError(pose, landmark, o.measurement, &b.H_r, &b.H_l);
  b.covariance = covariance;
  return b;
}

}  // namespace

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

void LandmarkFilter::Predict(const SE2& odometry, const Matrix3& information) {
  const ekf_internal::PosePrediction p = ekf_internal::PredictionOf(pose(), odometry, information, who_);
  PredictPose(p.mean, p.F, p.Q);
}

// A landmark seen twice in one call is added once and updated with the other sighting.
void LandmarkFilter::Observe(const std::vector<Observation>& observations) {
  ekf_internal::CheckLandmarkIds(observations, who_);
  std::vector<EkfUpdateBlock> known;
  std::vector<const Observation*> fresh;
  for (const Observation& o : observations) {
    if (!HasLandmark(o.point)) {
      fresh.push_back(&o);
      continue;
    }
    // At the current mean: unchanged within a joint update, the last update's result otherwise.
    known.push_back(
        ObservationBlock(pose(), Landmark(o.point), o, ekf_internal::CovarianceOf(o.information, who_)));
    if (!joint_update_) {
      Update(known);
      known.clear();
    }
  }
  if (joint_update_) Update(known);
  std::vector<EkfUpdateBlock> again;
  const SE2 updated = pose();
  for (const Observation* o : fresh) {
    const Matrix2 R = ekf_internal::CovarianceOf(o->information, who_);
    if (HasLandmark(o->point)) {
      again.push_back(ObservationBlock(updated, Landmark(o->point), *o, R));
      continue;
    }
    Matrix23 G_r;
    Matrix2 G_z;
    const Vector2 l = EkfInitialLandmark(updated, o->measurement, &G_r, &G_z);
    AugmentLandmark(o->point, l, G_r, G_z * R * G_z.transpose());
  }
  Update(again);
}

void LandmarkFilter::Apply(const Step& step) {
  if (const PoseEdge* link = ekf_internal::OdometryLink(step, pose_id_, who_, kind_))
    Predict(link->measurement, link->information);
  pose_id_ = step.pose;
  Observe(step.observations);
}

SE2 LandmarkFilter::pose() const {
  const Vector3 x = pose_vector();
  return SE2(x(0), x(1), x(2));
}

int LandmarkFilter::StateIndex(int id) const {
  return id < 0 || static_cast<std::size_t>(id) >= slot_.size() ? -1 : slot_[static_cast<std::size_t>(id)];
}

void LandmarkFilter::CheckNewLandmark(int id) const {
  if (id < 0) throw std::invalid_argument(std::string(who_) + ": negative landmark id");
  if (HasLandmark(id))
    throw std::invalid_argument(std::string(who_) + ": landmark " + std::to_string(id) + " is known");
}

void LandmarkFilter::AppendLandmark(int id) {
  const std::size_t j = static_cast<std::size_t>(id);
  if (j >= slot_.size()) slot_.resize(j + 1, -1);
  slot_[j] = dim_;
  ids_.push_back(id);
  dim_ += 2;
}

}  // namespace loopbench
