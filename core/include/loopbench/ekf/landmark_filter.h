#pragma once

// What the EKF (ekf_slam2d.h) and the compressed EKF (cekf/cekf_slam2d.h) share: the process and
// observation models, the nonlinear steps (Predict, Observe, Apply) written once on top of each filter's
// linear-Gaussian primitives, and the landmark id -> state index map. The state is (x, y, theta, l1x, l1y,
// ...), landmarks in order of first sighting.

#include <Eigen/Core>
#include <vector>

#include "loopbench/geometry/se2.h"
#include "loopbench/model/problem2d.h"
#include "loopbench/model/step.h"

namespace loopbench {

// One block of a linear-Gaussian measurement: z = H_r x_r + H_l l + v, v ~ N(0, covariance), given as
// its innovation z - (H_r x_r + H_l l) at the current mean (for the EKF: z - h(mean)).
struct EkfUpdateBlock {
  int landmark = 0;
  Vector2 innovation = Vector2::Zero();
  Matrix23 H_r = Matrix23::Zero();
  Matrix2 H_l = Matrix2::Zero();
  Matrix2 covariance = Matrix2::Identity();
};

// The process and inverse-observation models with their Jacobians, as the filters use them.
// X' = X * Z * v2t(e) at e = 0: J_new_x (Compose's J_c_a) and J_new_e = diag(R(theta'), 1).
SE2 EkfPredictPose(const SE2& x, const SE2& odometry, Matrix3* J_new_x, Matrix3* J_new_e);
// l = X * z = R z + t: J_l_x (TransformPoint's J_q_a) and J_l_z = R.
Vector2 EkfInitialLandmark(const SE2& x, const Vector2& z, Matrix23* J_l_x, Matrix2* J_l_z);

class LandmarkFilter {
 public:
  virtual ~LandmarkFilter() = default;

  // Odometry from the current pose to the next (g2o convention, information over its error):
  // PredictPose with the linearised process model.
  void Predict(const SE2& odometry, const Matrix3& information);
  // Observations from the current pose: landmarks known before the call are updated (jointly, or one
  // update each), new ones are then added from their measurement at the updated pose. Throws
  // std::invalid_argument on a negative landmark id or a non-positive-definite information.
  // Observation::point is the landmark id (any non-negative number); Observation::pose is not used.
  virtual void Observe(const std::vector<Observation>& observations);
  // One robot step (model/step.h): Predict along its link from the previous pose, then Observe. The filter
  // holds only the current pose, so every step but the first must have exactly one link, written from the
  // previous step's pose to the new one (odometry); the first step has none (the pose the constructor
  // took). Throws std::invalid_argument otherwise.
  void Apply(const Step& step);

  // Linear-Gaussian primitives. The pose becomes `mean` with J_new_old = F and added noise covariance Q.
  virtual void PredictPose(const Vector3& mean, const Matrix3& F, const Matrix3& Q) = 0;
  // Appends landmark `id` with l = mean, J_l_r = G_r and independent noise covariance N. Throws
  // std::invalid_argument when the id is negative or known.
  virtual void AugmentLandmark(int id, const Vector2& mean, const Matrix23& G_r, const Matrix2& noise) = 0;
  // One joint Kalman update with every block (each over the pose and one known landmark).
  virtual void Update(const std::vector<EkfUpdateBlock>& blocks) = 0;

  SE2 pose() const;
  virtual Vector3 pose_vector() const = 0;
  bool HasLandmark(int id) const { return StateIndex(id) >= 0; }
  virtual Vector2 Landmark(int id) const = 0;  // throws std::out_of_range when unknown
  // Index of a landmark's x in the state vector, -1 when unknown.
  int StateIndex(int id) const;
  int state_dimension() const { return dim_; }
  virtual Eigen::VectorXd mean() const = 0;
  virtual Eigen::MatrixXd covariance() const = 0;
  // Landmark ids in state order.
  const std::vector<int>& landmark_ids() const { return ids_; }

 protected:
  // `who` names the filter in error messages ("EkfSlam2D"), `kind` in Apply's ("EKF").
  LandmarkFilter(const char* who, const char* kind, bool joint_update)
      : who_(who), kind_(kind), joint_update_(joint_update) {}
  // Throws std::invalid_argument unless `id` may be added (non-negative, unknown).
  void CheckNewLandmark(int id) const;
  // Records landmark `id` at the end of the state (index state_dimension()), which grows by 2.
  void AppendLandmark(int id);
  const char* who() const { return who_; }

 private:
  const char* who_;
  const char* kind_;
  bool joint_update_;
  int dim_ = 3;
  std::vector<int> slot_;  // landmark id -> state index of its x, -1
  std::vector<int> ids_;
  int pose_id_ = -1;  // the step source's id of the current pose (Apply), -1 before the first step
};

}  // namespace loopbench
