#include "ceres/cost_functions.h"

#include <Eigen/Cholesky>
#include <stdexcept>
#include <string>

#include "loopbench/geometry/angles.h"
#include "loopbench/model/residuals.h"

namespace loopbench::internal {
namespace {

using RowMajor33 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

template <typename Matrix>
Matrix UpperCholesky(const Matrix& information) {
  if (!information.isApprox(information.transpose(), 1e-12) || !information.allFinite()) {
    throw std::invalid_argument("information matrix is not symmetric");
  }
  const Eigen::LLT<Matrix> llt(information);
  if (llt.info() != Eigen::Success) {
    throw std::invalid_argument("information matrix is not positive-definite");
  }
  return llt.matrixU();
}

SE2 PoseFromBlock(const double* x) { return SE2(x[0], x[1], x[2]); }

// The error of each kind of measurement at the two parameter blocks.
Vector3 ErrorOf(double const* const* blocks, const SE2& z, Matrix3* J_e_xi, Matrix3* J_e_xj) {
  return PoseEdgeError(PoseFromBlock(blocks[0]), PoseFromBlock(blocks[1]), z, J_e_xi, J_e_xj);
}
Vector2 ErrorOf(double const* const* blocks, const Vector2& z, Matrix23* J_e_x, Matrix2* J_e_l) {
  return ObservationError(PoseFromBlock(blocks[0]), Eigen::Map<const Vector2>(blocks[1]), z, J_e_x, J_e_l);
}

// r = U e, and J_r_k = U J_e_k (row-major) for each of the two blocks whose Jacobian Ceres asks for.
template <int R, int A, int B>
void Whiten(const Eigen::Matrix<double, R, R>& U, const Eigen::Matrix<double, R, 1>& e,
            const Eigen::Matrix<double, R, A>& J_e_a, const Eigen::Matrix<double, R, B>& J_e_b,
            double* residuals, double** jacobians) {
  Eigen::Map<Eigen::Matrix<double, R, 1>> r(residuals);
  r = U * e;
  if (jacobians == nullptr) return;
  if (jacobians[0] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, R, A, Eigen::RowMajor>> J_r_a(jacobians[0]);
    J_r_a = U * J_e_a;
  }
  if (jacobians[1] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, R, B, Eigen::RowMajor>> J_r_b(jacobians[1]);
    J_r_b = U * J_e_b;
  }
}

}  // namespace

Matrix3 SqrtInformation(const Matrix3& information) { return UpperCholesky(information); }
Matrix2 SqrtInformation(const Matrix2& information) { return UpperCholesky(information); }

template <int R, int A, int B, typename Measurement>
WhitenedCostFunction<R, A, B, Measurement>::WhitenedCostFunction(const Measurement& measurement,
                                                                 const Information& information)
    : measurement_(measurement), sqrt_information_(SqrtInformation(information)) {}

template <int R, int A, int B, typename Measurement>
bool WhitenedCostFunction<R, A, B, Measurement>::Evaluate(double const* const* parameters, double* residuals,
                                                          double** jacobians) const {
  Eigen::Matrix<double, R, A> J_e_a;
  Eigen::Matrix<double, R, B> J_e_b;
  const bool want_a = jacobians != nullptr && jacobians[0] != nullptr;
  const bool want_b = jacobians != nullptr && jacobians[1] != nullptr;
  const Eigen::Matrix<double, R, 1> e =
      ErrorOf(parameters, measurement_, want_a ? &J_e_a : nullptr, want_b ? &J_e_b : nullptr);
  Whiten(sqrt_information_, e, J_e_a, J_e_b, residuals, jacobians);
  return true;
}

template class WhitenedCostFunction<3, 3, 3, SE2>;
template class WhitenedCostFunction<2, 3, 2, Vector2>;

// Plus(x, d) = (x + d_x, y + d_y, wrap(theta + d_theta)); d Plus / d d at d = 0 is the identity.
bool PoseManifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  x_plus_delta[0] = x[0] + delta[0];
  x_plus_delta[1] = x[1] + delta[1];
  x_plus_delta[2] = NormalizeAngle(x[2] + delta[2]);
  return true;
}

bool PoseManifold::PlusJacobian(const double* /*x*/, double* jacobian) const {
  Eigen::Map<RowMajor33> J(jacobian);
  J.setIdentity();
  return true;
}

// Minus(y, x) = (y_x - x_x, y_y - x_y, wrap(y_theta - x_theta)); d Minus / d y at y = x is the identity.
bool PoseManifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  y_minus_x[0] = y[0] - x[0];
  y_minus_x[1] = y[1] - x[1];
  y_minus_x[2] = NormalizeAngle(y[2] - x[2]);
  return true;
}

bool PoseManifold::MinusJacobian(const double* /*x*/, double* jacobian) const {
  Eigen::Map<RowMajor33> J(jacobian);
  J.setIdentity();
  return true;
}

namespace {
ceres::Problem::Options ProblemOptions() {
  ceres::Problem::Options options;
  options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;  // the one PoseManifold is a member
  return options;
}
}  // namespace

CeresProblem2D::CeresProblem2D(const Problem2D& problem)
    : poses_(3 * problem.poses.size()), points_(2 * problem.points.size()), problem_(ProblemOptions()) {
  for (std::size_t p = 0; p < problem.poses.size(); ++p) {
    const SE2& x = problem.poses[p].estimate;
    double* block = &poses_[3 * p];
    block[0] = x.x();
    block[1] = x.y();
    block[2] = x.theta();
    problem_.AddParameterBlock(block, 3, &manifold_);
  }
  for (std::size_t l = 0; l < problem.points.size(); ++l) {
    double* block = &points_[2 * l];
    block[0] = problem.points[l].estimate.x();
    block[1] = problem.points[l].estimate.y();
    problem_.AddParameterBlock(block, 2);
  }
  for (const PoseEdge& edge : problem.edges) {
    problem_.AddResidualBlock(new PoseEdgeCostFunction(edge.measurement, edge.information), nullptr,
                              &poses_[3 * edge.from], &poses_[3 * edge.to]);
  }
  for (const Observation& obs : problem.observations) {
    problem_.AddResidualBlock(new ObservationCostFunction(obs.measurement, obs.information), nullptr,
                              &poses_[3 * obs.pose], &points_[2 * obs.point]);
  }
  for (int p : problem.GaugePoses()) problem_.SetParameterBlockConstant(&poses_[3 * p]);
  for (int l : problem.fixed_points) problem_.SetParameterBlockConstant(&points_[2 * l]);
}

void CeresProblem2D::CopyEstimatesTo(Problem2D* problem) const {
  for (std::size_t p = 0; p < problem->poses.size(); ++p) {
    problem->poses[p].estimate = SE2(poses_[3 * p], poses_[3 * p + 1], poses_[3 * p + 2]);
  }
  for (std::size_t l = 0; l < problem->points.size(); ++l) {
    problem->points[l].estimate = Vector2(points_[2 * l], points_[2 * l + 1]);
  }
}

ceres::Solver::Options MakeSolverOptions(const GroundTruthOptions& options) {
  ceres::Solver::Options solver;
  solver.minimizer_type = ceres::TRUST_REGION;
  solver.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  solver.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  solver.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  solver.max_num_iterations = options.max_iterations;
  solver.function_tolerance = options.function_tolerance;
  solver.gradient_tolerance = options.gradient_tolerance;
  solver.parameter_tolerance = options.parameter_tolerance;
  solver.num_threads = options.num_threads;
  solver.minimizer_progress_to_stdout = false;
  solver.logging_type = ceres::SILENT;
  return solver;
}

}  // namespace loopbench::internal
