// The global and relative state spaces of Olson's SGD (docs/sgd.md §1.12). Both use the incremental state's
// rules: learning rate 1 / (gamma iter), the step of pose b towards p_a (+) z clamped per dimension to the
// residual, and a preconditioner M summed from every constraint's diag(J^T W J). A constraint's step is
// spread over the variables it touches by the M-weighted least-norm solution of "move p_b - p_a (+) z by
// beta": delta_k = M_k^-1 J_k^T lambda with (sum_k J_k M_k^-1 J_k^T) lambda = beta, which for the incremental
// state's J = I is exactly its shares in proportion to 1 / M_k.

#include <Eigen/LU>
#include <algorithm>

#include "sgd_common.h"

namespace loopbench::sgd_internal {
namespace {

// 1 / M per dimension, 0 where M is not positive (a dimension without information takes no step).
Vector3 InverseDiagonal(const Vector3& m) {
  Vector3 w;
  for (int j = 0; j < 3; ++j) w[j] = m[j] > 0 ? 1.0 / m[j] : 0.0;
  return w;
}

// lambda = A^-1 beta, or false when A is singular or not finite (no step for this constraint).
bool SolveLambda(const Matrix3& a, const Vector3& beta, Vector3* lambda) {
  Matrix3 inverse;
  bool invertible = false;
  a.computeInverseWithCheck(inverse, invertible);
  if (!invertible) return false;
  *lambda = inverse * beta;
  return lambda->allFinite();
}

// diag(J^T W J) column by column.
Vector3 DiagonalOfJtWJ(const Matrix3& j, const Matrix3& w) {
  return Vector3(j.col(0).dot(w * j.col(0)), j.col(1).dot(w * j.col(1)), j.col(2).dot(w * j.col(2)));
}

// The state is each pose's own world (x, y, theta). A constraint touches p_a and p_b only:
// d(p_b - p_a (+) z)/dp_b = I and /dp_a = -[I, S q; 0, 1] (S q: the lever arm of theta_a on the prediction).
// The lowest-rank pose is the gauge and never moves. O(1) a constraint.
class GlobalState : public StateBase {
 public:
  using StateBase::StateBase;

  void Iterate(int iteration) override {
    const int n = static_cast<int>(poses_.size());
    std::vector<Vector3> m(n, Vector3::Zero());
    for (std::int64_t k = 0; k < store_.num_constraints(); ++k) {
      const SgdConstraint& c = store_.constraint(k);
      const Residual res = ResidualAt(store_, k, poses_);
      const Matrix3 w = WorldInformation(store_.information(k), poses_[c.a][2] + c.theta);
      m[c.b] += w.diagonal();
      if (c.a != 0) m[c.a] += DiagonalOfJtWJ(JacobianA(res.q), w);
    }
    weight_.resize(n);
    for (int i = 0; i < n; ++i) weight_[i] = InverseDiagonal(m[i]);

    const Vec alpha = LearningRate(Gamma(store_, poses_), iteration);
    ForEachInOrder([&](int index) {
      const SgdConstraint& c = store_.constraint(index);
      const Residual res = ResidualAt(store_, index, poses_);
      const bool moves_a = c.a != 0;
      const Vector3 beta = ClampedStep(res, moves_a ? 2 : 1, alpha);
      const Matrix3 j_a = JacobianA(res.q);
      Matrix3 a = weight_[c.b].asDiagonal();
      if (moves_a) a += j_a * weight_[c.a].asDiagonal() * j_a.transpose();
      Vector3 lambda;
      if (!SolveLambda(a, beta, &lambda)) return;
      const Vector3 step_b = weight_[c.b].cwiseProduct(lambda);
      for (int j = 0; j < 3; ++j) poses_[c.b][j] += step_b[j];
      if (moves_a) {
        const Vector3 step_a = weight_[c.a].cwiseProduct(j_a.transpose() * lambda);
        for (int j = 0; j < 3; ++j) poses_[c.a][j] += step_a[j];
      }
    });
  }

  std::size_t Bytes() const override { return StateBase::Bytes() + 2 * weight_.capacity() * sizeof(Vector3); }

 private:
  // J_e_pa with e = p_b - p_a (+) z and q = R(theta_a) t_z.
  static Matrix3 JacobianA(const Vector2& q) {
    Matrix3 j = -Matrix3::Identity();
    j(0, 2) = q.y();
    j(1, 2) = -q.x();
    return j;
  }

  std::vector<Vector3> weight_;  // 1 / M per pose
};

// The state is the chain of rigid-body transforms Delta_k = p_{k-1}^-1 p_k (k = 1 .. N-1, in id rank), so
// p_i = p_0 Delta_1 ... Delta_i. A step delta_k composes on the right, Delta_k <- Delta_k v2t(delta_k): it
// moves p_k by R(theta_k) delta_t and turns everything after k about p_k, so
// d(p_b)/d(delta_k) = [R(theta_k), S (t_b - t_k); 0, 1] for a < k <= b (p_a and p_a (+) z do not depend on
// it). A constraint touches the b - a transforms between its ends and invalidates the poses after a, which
// are recomposed when next read: O(N) a constraint.
class RelativeState : public StateBase {
 public:
  RelativeState(const SgdOptions& options, SgdConstraintStore* store) : StateBase(options, store) {
    const int n = static_cast<int>(poses_.size());
    delta_.resize(n);
    for (int k = 1; k < n; ++k) delta_[k] = Between(ToSe2(poses_[k - 1]), ToSe2(poses_[k]));
    valid_ = 0;
    Recompose(n - 1);  // the chain's poses in place of the file's (equal up to rounding)
  }

  void Iterate(int iteration) override {
    const int n = static_cast<int>(poses_.size());
    Recompose(n - 1);
    std::vector<Vector3> m(n, Vector3::Zero());
    for (std::int64_t i = 0; i < store_.num_constraints(); ++i) {
      const SgdConstraint& c = store_.constraint(i);
      const Matrix3 w = WorldInformation(store_.information(i), poses_[c.a][2] + c.theta);
      for (int k = c.a + 1; k <= c.b; ++k) m[k] += DiagonalOfJtWJ(Jacobian(k, c.b), w);
    }
    weight_.resize(n);
    for (int k = 1; k < n; ++k) weight_[k] = InverseDiagonal(m[k]);

    const Vec alpha = LearningRate(Gamma(store_, poses_), iteration);
    ForEachInOrder([&](int index) {
      const SgdConstraint& c = store_.constraint(index);
      Recompose(c.b);
      const Residual res = ResidualAt(store_, index, poses_);
      // p_b moves by beta (along r, towards p_a (+) z), to first order.
      const Vector3 beta = ClampedStep(res, c.b - c.a, alpha);
      Matrix3 a = Matrix3::Zero();
      for (int k = c.a + 1; k <= c.b; ++k) {
        const Matrix3 j = Jacobian(k, c.b);
        a += j * weight_[k].asDiagonal() * j.transpose();
      }
      Vector3 lambda;
      if (!SolveLambda(a, beta, &lambda)) return;
      for (int k = c.a + 1; k <= c.b; ++k) {
        const Vector3 step = weight_[k].cwiseProduct(Jacobian(k, c.b).transpose() * lambda);
        delta_[k] = delta_[k] * SE2::FromVector(step);
      }
      valid_ = std::min(valid_, c.a);
    });
    Recompose(n - 1);
  }

  std::size_t Bytes() const override {
    return StateBase::Bytes() + delta_.capacity() * sizeof(SE2) + 2 * weight_.capacity() * sizeof(Vector3);
  }

 private:
  static SE2 ToSe2(const Vec& p) { return SE2(p[0], p[1], p[2]); }

  // d(p_b)/d(delta_k) at the current poses (valid up to b).
  Matrix3 Jacobian(int k, int b) const {
    Matrix3 j = Matrix3::Identity();
    const double c = std::cos(poses_[k][2]), s = std::sin(poses_[k][2]);
    j(0, 0) = c, j(0, 1) = -s, j(1, 0) = s, j(1, 1) = c;
    j(0, 2) = -(poses_[b][1] - poses_[k][1]);
    j(1, 2) = poses_[b][0] - poses_[k][0];
    return j;
  }

  // Poses valid_ + 1 .. last from the chain.
  void Recompose(int last) {
    for (int k = valid_ + 1; k <= last; ++k) {
      const SE2 p = ToSe2(poses_[k - 1]) * delta_[k];
      poses_[k] = {p.x(), p.y(), p.theta()};
    }
    valid_ = std::max(valid_, last);
  }

  std::vector<SE2> delta_;       // delta_[k], k >= 1
  std::vector<Vector3> weight_;  // 1 / M per transform
  int valid_ = 0;                // poses_[0 .. valid_] agree with the chain
};

}  // namespace

std::unique_ptr<StateBase> MakeGlobalState(const SgdOptions& options, SgdConstraintStore* store) {
  return std::make_unique<GlobalState>(options, store);
}

std::unique_ptr<StateBase> MakeRelativeState(const SgdOptions& options, SgdConstraintStore* store) {
  return std::make_unique<RelativeState>(options, store);
}

}  // namespace loopbench::sgd_internal
