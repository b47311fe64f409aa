#pragma once

// Linearisation of loopbench's 2-D error terms into the whitened rows a treemap leaf holds (docs/treemap.md
// §1.2, §1.12 item 2). For an error e(x) with information Omega = U^T U (U upper triangular) linearised at
// x0: A = U J, b = U (J x0 - e(x0)), over the absolute variables x (the backend minimises ||A x - b||^2).
// The errors are exactly model/residuals.h's (g2o's), not the original treemap's odometry formula
// (docs/treemap.md §2). theta variables are unwrapped (rows are linear in them); only the angular error at
// x0 is wrapped, so a row is the linear model of the wrapped error around x0 (§4).

#include <Eigen/Core>
#include <vector>

#include "loopbench/geometry/se2.h"
#include "loopbench/treemap/backend.h"

namespace loopbench {

// Whitened rows over a fixed list of variable blocks: a.cols() == sum of the blocks' sizes.
struct LinearRows {
  Eigen::MatrixXd a;
  Eigen::VectorXd b;
};

// U with Omega = U^T U. Throws std::invalid_argument unless Omega is symmetric positive-definite.
Matrix3 UpperSqrtInformation(const Matrix3& information);
Matrix2 UpperSqrtInformation(const Matrix2& information);

// Pose edge z ~ Xi^-1 Xj at (xi, xj): 3 rows over (xi.x, xi.y, xi.theta, xj.x, xj.y, xj.theta), with
// J_e_xi, J_e_xj of PoseEdgeError (residuals.h).
LinearRows LinearizePoseEdge(const SE2& xi, const SE2& xj, const SE2& z, const Matrix3& information);

// Observation z ~ Ri^T (l - ti) at (xi, l): 2 rows over (xi.x, xi.y, xi.theta, l.x, l.y), with J_e_xi, J_e_l
// of ObservationError. At a landmark initialised from this measurement (l = xi * z) the theta column is
// built from the measured relative position, as docs/treemap.md §4 asks.
LinearRows LinearizeObservation(const SE2& xi, const Vector2& l, const Vector2& z,
                                const Matrix2& information);

// Absolute prior on a pose, e = (x - m.x, y - m.y, wrap(theta - m.theta)): 3 rows over (x, y, theta). Fixes
// the gauge (docs/treemap.md §4).
LinearRows LinearizePosePrior(const SE2& x, const SE2& mean, const Matrix3& information);

// Stacks LinearRows into one leaf, merging columns of variables that occur in several pieces.
class LeafBuilder {
 public:
  // `variables` are the scalar ids of rows.a's columns, in order.
  void Add(const std::vector<int>& variables, const LinearRows& rows);
  TreemapLeaf Build() const;
  bool empty() const { return pieces_.empty(); }

 private:
  struct Piece {
    std::vector<int> variables;
    LinearRows rows;
  };
  std::vector<Piece> pieces_;
};

}  // namespace loopbench
