#pragma once

// The Ceres side of the ground truth (internal): analytic cost functions for loopbench's two error terms,
// the pose manifold, and the mirror of a Problem2D as a ceres::Problem.
//
// Every residual is r = U e with Omega = U^T U (U = information.llt().matrixU()), so |r|^2 = e^T Omega e and
// Ceres' cost (1/2 sum |r|^2) is chi2 / 2. Ceres' pose_graph_2d example whitens with L (Omega = L L^T) as
// r = L e, which minimises e^T L^T L e != e^T Omega e for anisotropic information: do not copy it.

#include <ceres/manifold.h>
#include <ceres/problem.h>
#include <ceres/sized_cost_function.h>
#include <ceres/solver.h>

#include <vector>

#include "loopbench/ceres/ground_truth.h"
#include "loopbench/geometry/se2.h"
#include "loopbench/model/problem2d.h"

namespace loopbench::internal {

// U with Omega = U^T U (upper-triangular Cholesky factor). Throws std::invalid_argument unless Omega is
// symmetric positive-definite.
Matrix3 SqrtInformation(const Matrix3& information);
Matrix2 SqrtInformation(const Matrix2& information);

// r = U e over two parameter blocks of A and B doubles, e and its Jacobians given by the error of the
// measurement's kind (model/residuals.h):
//   PoseEdgeCostFunction: e = PoseEdgeError(X_i, X_j, Z) between pose blocks (x, y, theta);
//   ObservationCostFunction: e = ObservationError(X_i, l, z) between a pose block and a point block (x, y).
// Throws std::invalid_argument unless the information is symmetric positive-definite.
template <int R, int A, int B, typename Measurement>
class WhitenedCostFunction final : public ceres::SizedCostFunction<R, A, B> {
 public:
  using Information = Eigen::Matrix<double, R, R>;
  WhitenedCostFunction(const Measurement& measurement, const Information& information);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

  const Information& sqrt_information() const { return sqrt_information_; }

 private:
  Measurement measurement_;
  Information sqrt_information_;
};
using PoseEdgeCostFunction = WhitenedCostFunction<3, 3, 3, SE2>;
using ObservationCostFunction = WhitenedCostFunction<2, 3, 2, Vector2>;

// A pose (x, y, theta) with additive updates: Plus(x, d) = x + d and Minus(y, x) = y - x, theta wrapped by
// NormalizeAngle in both. Ambient and tangent size 3; both Jacobians are the identity.
class PoseManifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 3; }
  int TangentSize() const override { return 3; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

// A Problem2D as a ceres::Problem: one 3-double block per pose (on PoseManifold), one 2-double block per
// point, a residual block per edge and observation; the gauge poses and fixed points are constant. The
// parameter blocks start at the problem's estimates.
class CeresProblem2D {
 public:
  explicit CeresProblem2D(const Problem2D& problem);
  CeresProblem2D(const CeresProblem2D&) = delete;
  CeresProblem2D& operator=(const CeresProblem2D&) = delete;

  ceres::Problem& problem() { return problem_; }
  // Writes the current parameter blocks into the estimates of *problem (the one this was built from).
  void CopyEstimatesTo(Problem2D* problem) const;

 private:
  PoseManifold manifold_;       // shared by every pose block; outlives problem_ (declared first)
  std::vector<double> poses_;   // 3 per pose
  std::vector<double> points_;  // 2 per point
  ceres::Problem problem_;
};

// Levenberg-Marquardt, sparse normal Cholesky on SuiteSparse, silent, with the iteration cap, tolerances
// and threads of `options`.
ceres::Solver::Options MakeSolverOptions(const GroundTruthOptions& options);

}  // namespace loopbench::internal
