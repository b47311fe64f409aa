#pragma once

// What the three SGD state spaces (docs/sgd.md §1.2, §1.12) share: the constraint store they read and
// update (sgd/constraint_store.h), the world-frame residual and information, the learning rate's gamma, the
// per-dimension clamp and the order of constraints. Internal to core/src/sgd.

#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <vector>

#include "loopbench/geometry/angles.h"
#include "loopbench/model/problem2d.h"
#include "loopbench/sgd/constraint_store.h"
#include "loopbench/sgd/olson.h"

namespace loopbench::sgd_internal {

using Vec = std::array<double, 3>;

// A constraint in Olson's orientation, a < b in id rank, z ~ p_a^-1 p_b, information in a's frame: the
// online engine's (sgd/incremental.cc); the batch states read SgdConstraintStore.
struct Constraint {
  int a, b;
  SE2 z;
  Matrix3 information;
};

// The information in the world frame. g2o's error is e = t2v(Z^-1 Xa^-1 Xb), whose translation lives in the
// frame of p_a (+) z: e = -B^T r with B = blockdiag(R(theta_a + theta_z), 1) and r the world-frame residual,
// so e^T Omega e = r^T W r with W = B Omega B^T. (Olson's paper states the covariance in a's frame and
// rotates by theta_a alone; the two agree for isotropic x/y information such as M3500's.)
// diag(W), with (c, s) = (cos, sin) of theta_a + theta_z:
inline Vector3 WorldInformationDiagonal(const Matrix3& o, double c, double s) {
  return Vector3(c * c * o(0, 0) - 2 * c * s * o(0, 1) + s * s * o(1, 1),
                 s * s * o(0, 0) + 2 * c * s * o(0, 1) + c * c * o(1, 1), o(2, 2));
}

// W r = B Omega B^T r, without forming W.
inline Vector3 WorldInformationTimes(const Matrix3& o, double c, double s, const Vector3& r) {
  const Vector3 local(c * r.x() + s * r.y(), -s * r.x() + c * r.y(), r.z());  // R^T r
  const Vector3 w = o * local;
  return Vector3(c * w.x() - s * w.y(), s * w.x() + c * w.y(), w.z());
}

// W itself, for the state spaces whose Jacobians mix dimensions.
inline Matrix3 WorldInformation(const Matrix3& o, double theta) {
  Matrix3 b = Matrix3::Identity();
  b.topLeftCorner<2, 2>() = Rotation(theta);
  return b * o * b.transpose();
}

// One constraint's residual at the current poses: r = (p_a (+) z) - p_b in the world frame (theta wrapped),
// d = 2 W r, and q = R(theta_a) t_z, the world offset from p_a to its prediction of p_b.
struct Residual {
  Vector3 r, d;
  Vector2 q;
};

inline Residual ResidualAt(double zx, double zy, double ztheta, const Matrix3& information, const Vec& pa,
                           const Vec& pb) {
  const double cos_a = std::cos(pa[2]), sin_a = std::sin(pa[2]);
  Residual out;
  out.q = Vector2(cos_a * zx - sin_a * zy, sin_a * zx + cos_a * zy);
  // Summed left to right as the incremental engine always has, so that its results stay bit for bit.
  out.r = Vector3(pa[0] + cos_a * zx - sin_a * zy - pb[0], pa[1] + sin_a * zx + cos_a * zy - pb[1],
                  NormalizeAngle(pa[2] + ztheta - pb[2]));
  const double theta_e = pa[2] + ztheta;
  out.d = 2.0 * WorldInformationTimes(information, std::cos(theta_e), std::sin(theta_e), out.r);
  return out;
}

inline Residual ResidualAt(const Constraint& c, const Vec& pa, const Vec& pb) {
  return ResidualAt(c.z.x(), c.z.y(), c.z.theta(), c.information, pa, pb);
}

// Constraint k of the store at the current poses.
inline Residual ResidualAt(const SgdConstraintStore& store, std::int64_t k, const std::vector<Vec>& poses) {
  const SgdConstraint& c = store.constraint(k);
  return ResidualAt(c.x, c.y, c.theta, store.information(k), poses[c.a], poses[c.b]);
}

// gamma_j = min over constraints of W_jj at the current poses (docs/sgd.md §1.4).
Vec Gamma(const SgdConstraintStore& store, const std::vector<Vec>& poses);

// The clamped step of pose b towards p_a (+) z (§1.3, §1.6): beta_j = span alpha_j d_j, |beta_j| <= |r_j|.
inline Vector3 ClampedStep(const Residual& res, double span, const Vec& alpha) {
  Vector3 beta;
  for (int j = 0; j < 3; ++j) {
    beta[j] = span * alpha[j] * res.d[j];
    // Never move b past the constraint's optimum (nor by a NaN: gamma can underflow to 0).
    if (!(std::abs(beta[j]) <= std::abs(res.r[j]))) beta[j] = res.r[j];
  }
  return beta;
}

inline Vec LearningRate(const Vec& gamma, int iteration) {
  Vec alpha;
  for (int j = 0; j < 3; ++j) alpha[j] = 1.0 / (gamma[j] * iteration);
  return alpha;
}

// Fisher-Yates with the engine's raw bits: the same order on every standard library (std::shuffle's is
// implementation-defined).
inline void Shuffle(std::vector<int>* order, std::mt19937_64* engine) {
  for (size_t i = order->size(); i > 1; --i) std::swap((*order)[i - 1], (*order)[(*engine)() % i]);
}

// A state space over the store: its poses are the state (updated in place), its constraints the data.
class StateBase {
 public:
  StateBase(const SgdOptions& options, SgdConstraintStore* store);
  virtual ~StateBase() = default;
  virtual void Iterate(int iteration) = 0;
  // Heap bytes of the state besides the store at its peak in an iteration (from sizes).
  virtual std::size_t Bytes() const { return order_.capacity() * sizeof(int); }

 protected:
  // Calls f(k) for every constraint index k in the order of the next pass (reshuffled with
  // Order::kShuffled, file order otherwise).
  template <typename F>
  void ForEachInOrder(F&& f) {
    const int m = static_cast<int>(store_.num_constraints());
    if (options_.order != SgdOptions::Order::kShuffled) {
      for (int k = 0; k < m; ++k) f(k);
      return;
    }
    if (order_.empty()) {  // built on first use: file order needs no copy of it
      order_.resize(m);
      for (int k = 0; k < m; ++k) order_[k] = k;
    }
    Shuffle(&order_, &engine_);
    for (int k : order_) f(k);
  }

  SgdOptions options_;
  SgdConstraintStore& store_;
  std::vector<Vec>& poses_;  // the store's: world (x, y, theta) by rank

 private:
  std::mt19937_64 engine_;
  std::vector<int> order_;
};

// The state spaces besides the incremental one (olson.cc): sgd/state_spaces.cc.
std::unique_ptr<StateBase> MakeGlobalState(const SgdOptions& options, SgdConstraintStore* store);
std::unique_ptr<StateBase> MakeRelativeState(const SgdOptions& options, SgdConstraintStore* store);

}  // namespace loopbench::sgd_internal
