#pragma once

// The numerical parts EkfSlam2D and CekfSlam2D (the same filter, run on a local area) share besides their
// base class (ekf/landmark_filter.h): the noise of a measurement, the step's prediction, the prediction and
// augmentation of a covariance, the Kalman gain of a joint update with its noise floor, the checks of a
// step's link and the storage growth. Internal to core/src/ekf and core/src/cekf.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <stdexcept>
#include <string>
#include <vector>

#include "loopbench/ekf/ekf_slam2d.h"
#include "loopbench/geometry/se2.h"
#include "loopbench/model/step.h"

namespace loopbench::ekf_internal {

// The covariance of a measurement, Omega^-1. Throws std::invalid_argument ("<who>: information matrix is
// not symmetric positive-definite") otherwise.
Matrix2 CovarianceOf(const Matrix2& information, const char* who);
Matrix3 CovarianceOf(const Matrix3& information, const char* who);

// The process model from `pose` along `odometry` (EkfPredictPose): the new pose, F = J_new_x and the
// added noise Q = J_new_e Omega^-1 J_new_e^T.
struct PosePrediction {
  Vector3 mean;
  Matrix3 F;
  Matrix3 Q;
};
PosePrediction PredictionOf(const SE2& pose, const SE2& odometry, const Matrix3& information,
                            const char* who);

// On a covariance P whose rows 0..2 are the pose: P_rr <- F P_rr F^T + Q, P_r* <- F P_r* (O(n)).
void PredictCovariance(const Matrix3& F, const Matrix3& Q, Eigen::Ref<Eigen::MatrixXd> P);
// P is (k + 2) x (k + 2), its top-left k x k the covariance so far (pose at 0..2): fills the last two rows
// and columns with a landmark l = f(pose, z), J_l_r = G_r and noise N: P_l* = G_r P_r*,
// P_ll = G_r P_rr G_r^T + N (symmetrised).
void AugmentCovariance(const Matrix23& G_r, const Matrix2& noise, Eigen::Ref<Eigen::MatrixXd> P);

// One joint Kalman update with every block on the covariance P (pose at 0..2, block i's landmark at
// at[i]): S = H P H^T + R with each block's R raised to the noise floor (EkfSlam2D::Update), S = L L^T,
// W = P H^T L^-T and v = L^-1 y. Then x += W v and P -= W W^T (ApplyGain); other quantities linear in the
// state follow from L (the CEKF's auxiliaries).
struct KalmanGain {
  Eigen::LLT<Eigen::MatrixXd> llt;  // of S
  Eigen::MatrixXd W;
  Eigen::VectorXd v;
  int floored_blocks = 0;  // block covariances raised to the floor
};
// Throws std::runtime_error ("<who>: innovation covariance not positive-definite") when S is not.
KalmanGain GainOf(const std::vector<EkfUpdateBlock>& blocks, const std::vector<int>& at,
                  const Eigen::Ref<const Eigen::MatrixXd>& P, const char* who);
void ApplyGain(const KalmanGain& gain, Eigen::Ref<Eigen::VectorXd> x, Eigen::Ref<Eigen::MatrixXd> P);

// The odometry link of a step for a filter at pose `pose_id` (-1 before the first step): nullptr for the
// first step, which must have no link; otherwise the one link from pose_id to step.pose. Throws
// std::invalid_argument ("<who>::Apply (pose p): ..., the <name> takes one link per step ...") otherwise.
const PoseEdge* OdometryLink(const Step& step, int pose_id, const char* who, const char* name);

// Throws std::invalid_argument ("<who>: negative landmark id") when an observation names one.
void CheckLandmarkIds(const std::vector<Observation>& observations, const char* who);

// Grows the storage (mean, cov) to hold `dimension` variables: new capacity max(dimension,
// ceil(growth_factor * old)); the top-left `keep` entries are kept (none before the first allocation), the
// new ones zeroed when `zero`, otherwise left uninitialised. Counts allocated, peak and reallocations.
void GrowStorage(int dimension, Eigen::Index keep, double growth_factor, bool zero, Eigen::VectorXd* mean,
                 Eigen::MatrixXd* cov, EkfSummary* summary);

// `options` when valid; throws std::invalid_argument ("<name>: <why>") otherwise.
template <class Options>
const Options& Validated(const Options& options, const char* name) {
  if (std::string why; !options.IsValid(&why)) throw std::invalid_argument(std::string(name) + ": " + why);
  return options;
}

// A new filter's storage: room for the pose and options.reserve_landmarks landmarks (GrowStorage), holding
// the first pose and options.first_pose_covariance.
void StartStorage(const EkfOptions& options, const SE2& first_pose, bool zero, Eigen::VectorXd* mean,
                  Eigen::MatrixXd* cov, EkfSummary* summary);

}  // namespace loopbench::ekf_internal
