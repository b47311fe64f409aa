#pragma once

// The compressed EKF (Guivant & Nebot 2001) of the treemap papers' complexity table (docs/cekf.md): the
// same 2-D landmark SLAM filter as ekf/ekf_slam2d.h (same Step model, process and observation models,
// same state order), but each step only touches a local area, the robot and the landmarks of the current
// area, in O(k^2); the effect on the rest of the map is carried by three auxiliary matrices and applied
// to the whole covariance by one compressed global update when the robot leaves the area. After a global
// update the full mean and covariance equal the EKF's on the same steps, to rounding (tests/cekf_test.cc).

#include <Eigen/Core>
#include <vector>

#include "loopbench/ekf/ekf_slam2d.h"  // EkfOptions, EkfSummary
#include "loopbench/ekf/landmark_filter.h"

namespace loopbench {

// The EKF's options (the first pose's covariance, storage reserved and its growth, one joint update per
// Observe() call), and the area rule (docs/cekf.md): an Observe() call that sees a known landmark outside
// the area, or whose new landmarks would take the area beyond max_area_landmarks (0: no cap), first
// applies the global update and starts a new area holding the landmarks that call sees and those seen in
// the last keep_recent_steps calls (most recent first, up to the cap; 0: every landmark of the old area).
struct CekfOptions : EkfOptions {
  int max_area_landmarks = 60;
  int keep_recent_steps = 10;

  bool IsValid(std::string* error) const;
};

// The EKF's counters, with updates the local ones, floored_blocks at the EKF's noise floor and
// reallocations of the global storage; then the areas'.
struct CekfSummary : EkfSummary {
  int global_updates = 0;     // compressed global updates (area switches and GlobalUpdate() calls)
  int switches_inactive = 0;  // area switches because a landmark outside the area was seen
  int switches_full = 0;      // area switches because the area would exceed max_area_landmarks
  int area_landmarks = 0;     // in the current area
  int max_area_landmarks_seen = 0;
  int area_start_dimension = 0;         // robot and landmarks the current area started with (A0)
  std::int64_t global_update_rows = 0;  // sum over global updates of A0's dimension (the k of k n^2)
  std::size_t auxiliary_bytes = 0;      // the local covariance, phi, psi, beta and the local mean
};

// State (x, y, theta, l1x, l1y, ...) in the EKF's order (landmarks in order of first sighting), split into
// the area A (robot and the area's landmarks) and the rest B. With A0 the area's variables at its start
// and P0 the covariance then, the filter holds the current x_A, P_AA and
//   phi  (|A| x |A0|): P_AB = phi P0_{A0 B},
//   psi  (|A0| x |A0|): P_BB = P0_BB - P0_{B A0} psi P0_{A0 B},
//   beta (|A0|):        x_B = x0_B + P0_{B A0} beta.
// Cost: Predict O(|A0|), an update with q observations O(q k^2 + q k |A0|), a global update
// O(|A0| n^2 + k |A0| n) (k = |A|, n = state dimension). Memory: the full covariance (8 n^2 bytes, as
// the EKF's) plus O(k^2) auxiliaries.
class CekfSlam2D final : public LandmarkFilter {
 public:
  // Throws std::invalid_argument when !options.IsValid().
  CekfSlam2D(const CekfOptions& options, const SE2& first_pose);

  // The area rule first, then LandmarkFilter::Observe on the area (every known landmark observed is in it).
  void Observe(const std::vector<Observation>& observations) override;

  // The primitives on the area, as the EKF's (Update with the EKF's noise floor on each block's
  // covariance). Update() first switches to an area that also holds any inactive landmark it names.
  void PredictPose(const Vector3& mean, const Matrix3& F, const Matrix3& Q) override;
  void AugmentLandmark(int id, const Vector2& mean, const Matrix23& G_r, const Matrix2& noise) override;
  void Update(const std::vector<EkfUpdateBlock>& blocks) override;

  // The compressed global update, then a new area of the robot and `landmarks` (known ids; throws
  // std::invalid_argument otherwise). GlobalUpdate() keeps the current area's landmarks.
  void SwitchArea(const std::vector<int>& landmarks);
  void GlobalUpdate();
  // True right after a global update (nothing pending): the stored full state is current.
  bool synchronized() const;

  Vector3 pose_vector() const override { return xa_.head<3>(); }
  bool IsActive(int id) const;
  // Current for the area's landmarks; for the others, as of the last global update.
  Vector2 Landmark(int id) const override;
  // The full current mean and covariance, equal to the EKF's (the same state indices). When
  // !synchronized(), the pending global update is applied to a copy (O(|A0| n^2)).
  Eigen::VectorXd mean() const override;
  Eigen::MatrixXd covariance() const override;
  // Landmark ids of the current area, in local order.
  std::vector<int> area_landmarks() const;
  const CekfSummary& summary() const { return summary_; }
  const CekfOptions& options() const { return options_; }

 private:
  void Reserve(int dimension);
  // C = P0_{A0 *}: the stored covariance's rows of A0 (columns up to stored_dim_).
  Eigen::MatrixXd StartRows() const;
  // The compressed update into (mean, cov), which hold the state as of the area's start up to stored_dim_.
  void CompressMean(const Eigen::MatrixXd& C, Eigen::Ref<Eigen::VectorXd> mean) const;
  void CompressCovariance(const Eigen::MatrixXd& C, Eigen::Ref<Eigen::MatrixXd> cov) const;
  void StartArea(const std::vector<int>& landmarks);
  // The area rule for one Observe() call; switches when it says so.
  void ApplyAreaRule(const std::vector<Observation>& observations);
  std::vector<int> RecentLandmarks(const std::vector<int>& must, int cap) const;
  void UpdateCounters();

  CekfOptions options_;
  int stored_dim_ = 3;  // the part of mean_ / cov_ written by the last global update
  Eigen::VectorXd mean_;
  Eigen::MatrixXd cov_;         // capacity x capacity; as of the last global update
  std::vector<int> local_;      // landmark id -> local index of its x in the area, -1
  std::vector<int> last_seen_;  // landmark id -> the Observe() call that last saw it
  // The area: local index -> state index (0..2 the robot), its mean and covariance; A0 and phi, psi, beta.
  std::vector<int> area_;
  std::vector<int> start_;
  Eigen::VectorXd xa_;
  Eigen::MatrixXd Paa_;
  Eigen::MatrixXd phi_;
  Eigen::MatrixXd psi_;
  Eigen::VectorXd beta_;
  bool pending_ = false;  // local work since the last global update
  int observe_calls_ = 0;
  CekfSummary summary_;
};

nlohmann::json ToJson(const CekfOptions& options);
nlohmann::json ToJson(const CekfSummary& summary);

}  // namespace loopbench
