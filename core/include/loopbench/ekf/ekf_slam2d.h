#pragma once

// The EKF baseline of the treemap papers' complexity table (docs/treemap.md §3c: "EKF n^2"; this
// implementation: docs/treemap.md §3d): 2-D landmark SLAM with one Gaussian over the current pose and every landmark and
// its full covariance. Old poses are marginalised by the prediction, so the state never holds them.
// Models and conventions are those of every other engine (model/residuals.h); they, the cost and the
// memory are stated at EkfSlam2D below. The nonlinear steps (Predict, Observe) only linearise and call the
// public linear-Gaussian primitives, which tests/ekf_test.cc checks against batch least squares.

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "loopbench/ekf/landmark_filter.h"
#include "loopbench/geometry/se2.h"

namespace loopbench {

struct EkfOptions {
  // Covariance of the first pose. Zero: the first pose is known exactly, the gauge Ceres' ground truth
  // uses (it holds the lowest-id pose fixed), so the two estimate the same thing.
  Matrix3 first_pose_covariance = Matrix3::Zero();
  // Covariance storage reserved up front, in landmarks (0: grow on demand).
  int reserve_landmarks = 0;
  // New capacity = max(needed, growth_factor * old capacity) when the state outgrows the storage.
  double growth_factor = 1.5;
  // Observe(): all observations of landmarks known before the call in one joint update (one pass over the
  // covariance) rather than one update each. Equal in the linear-Gaussian case.
  bool joint_update = true;

  bool IsValid(std::string* error) const;
};

struct EkfSummary {
  int predictions = 0;
  int augmentations = 0;                 // landmarks added (first sightings)
  int updates = 0;                       // Update() calls (Kalman gain computations)
  std::int64_t update_rows = 0;          // scalar measurement rows folded in by updates
  int floored_blocks = 0;                // observation covariances raised to the noise floor (Update)
  int reallocations = 0;                 // covariance storage grown
  int landmarks = 0;                     // in the state
  int state_dimension = 0;               // 3 + 2 * landmarks
  std::size_t covariance_bytes = 0;      // 8 * state_dimension^2: the full covariance
  std::size_t allocated_bytes = 0;       // covariance storage held (capacity^2 doubles)
  std::size_t peak_allocated_bytes = 0;  // during a reallocation both old and new storage are held
};

// One Gaussian over the current pose and every landmark, with its full covariance; theta stays unwrapped
// (the observation model is periodic in it). Odometry z ~ X_{k-1}^-1 X_k with information Omega (g2o
// EDGE_SE2): its error e = t2v(Z^-1 X_{k-1}^-1 X_k) ~ N(0, Omega^-1) gives the process model
// X_k = X_{k-1} Z v2t(e). Observation z ~ R^T (l - t) in the robot frame (g2o EDGE_SE2_XY). A first
// sighting augments the state with l = X z (the measurement is used up there, not also in an update);
// later sightings are Kalman updates. Cost: Predict and AugmentLandmark O(n) in the state size n; Update
// with q observations O(q n^2 + q^2 n + q^3). Memory: 8 n^2 bytes of covariance, capacity grown by
// growth_factor so that augmentation is amortised O(n) (EkfSummary::allocated_bytes).
class EkfSlam2D final : public LandmarkFilter {
 public:
  // Throws std::invalid_argument when !options.IsValid().
  EkfSlam2D(const EkfOptions& options, const SE2& first_pose);

  // P_rr <- F P_rr F^T + Q, P_r* <- F P_r*.
  void PredictPose(const Vector3& mean, const Matrix3& F, const Matrix3& Q) override;
  // P_ll = G_r P_rr G_r^T + N, P_l* = G_r P_r*.
  void AugmentLandmark(int id, const Vector2& mean, const Matrix23& G_r, const Matrix2& noise) override;
  // A block covariance finer than the state covariance resolves in double precision (a few roundings of
  // |H| |P| |H|^T) is raised to that floor, so that huge observation information (1e200) constrains the
  // state to double precision instead of making S indefinite (EkfSummary::floored_blocks counts them).
  void Update(const std::vector<EkfUpdateBlock>& blocks) override;

  Vector3 pose_vector() const override { return mean_.head<3>(); }
  Vector2 Landmark(int id) const override;
  Eigen::VectorXd mean() const override { return mean_.head(state_dimension()); }
  // The full covariance (a copy: O(n^2)).
  Eigen::MatrixXd covariance() const override {
    return cov_.topLeftCorner(state_dimension(), state_dimension());
  }
  const EkfSummary& summary() const { return summary_; }
  const EkfOptions& options() const { return options_; }

 private:
  void Reserve(int dimension);

  EkfOptions options_;
  Eigen::VectorXd mean_;
  Eigen::MatrixXd cov_;  // capacity x capacity; the top-left n x n is the covariance
  EkfSummary summary_;
};

nlohmann::json ToJson(const EkfOptions& options);
nlohmann::json ToJson(const EkfSummary& summary);

}  // namespace loopbench
