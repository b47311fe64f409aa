// libloopbench_ceres.so: the Ceres side of loopbench::core (ceres_module.h), loaded by core on its first
// Ceres solve. Everything here is hidden except the extern "C" entry points.

#include "ceres/ceres_module.h"

#include <ceres/cost_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>
#include <ceres/types.h>

#include <algorithm>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

#include "ceres/cost_functions.h"

#define LOOPBENCH_EXPORT extern "C" __attribute__((visibility("default")))

namespace loopbench::internal {
namespace {

// r = a x - b over one scalar parameter block per column of a.
class LinearLeafCost final : public ceres::CostFunction {
 public:
  explicit LinearLeafCost(const TreemapLeaf& leaf) : a_(leaf.a), b_(leaf.b) {
    set_num_residuals(static_cast<int>(a_.rows()));
    for (Eigen::Index k = 0; k < a_.cols(); ++k) mutable_parameter_block_sizes()->push_back(1);
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    Eigen::Map<Eigen::VectorXd> r(residuals, a_.rows());
    r = -b_;
    for (Eigen::Index k = 0; k < a_.cols(); ++k) r += a_.col(k) * parameters[k][0];
    if (jacobians != nullptr) {
      for (Eigen::Index k = 0; k < a_.cols(); ++k) {
        if (jacobians[k] == nullptr) continue;
        Eigen::Map<Eigen::VectorXd>(jacobians[k], a_.rows()) = a_.col(k);  // rows x 1, row-major = column
      }
    }
    return true;
  }

 private:
  Eigen::MatrixXd a_;
  Eigen::VectorXd b_;
};

// CeresSolveFn: one Levenberg-Marquardt run of the ground truth from the problem's estimates.
void Solve(const GroundTruthOptions& options, Problem2D* problem, CeresRun* run) {
  const ceres::Solver::Options solver_options = MakeSolverOptions(options);
  std::string error;
  if (!solver_options.IsValid(&error)) throw std::runtime_error("SolveGroundTruth: Ceres options: " + error);
  ceres::Solver::Summary summary;
  CeresProblem2D ceres_problem(*problem);
  ceres::Solve(solver_options, &ceres_problem.problem(), &summary);
  ceres_problem.CopyEstimatesTo(problem);
  // Iterations: the LM iterations Ceres completed, its own count (Summary::iterations[0] is the start).
  // Not num_successful_steps + num_unsuccessful_steps, which also counts iteration 0 as a successful
  // step (201 at a cap of 200). A trial step that meets the function or parameter tolerance is discarded
  // by Ceres and not counted.
  // With nothing to optimise (every block constant) Ceres records no iteration at all.
  run->iterations = std::max(0, static_cast<int>(summary.iterations.size()) - 1);
  run->converged = summary.termination_type == ceres::CONVERGENCE;
  run->termination = summary.message;
}

// CeresSolveLeavesFn.
void SolveLeaves(const std::vector<TreemapLeaf>& leaves, const LinearSolveOptions& options,
                 LinearSolveResult* out) {
  int size = 0;
  for (const TreemapLeaf& leaf : leaves) {
    if (leaf.a.cols() != static_cast<Eigen::Index>(leaf.variables.size()) || leaf.b.size() != leaf.a.rows()) {
      throw std::invalid_argument("SolveLeavesWithCeres: malformed leaf");
    }
    for (int v : leaf.variables) {
      if (v < 0) throw std::invalid_argument("SolveLeavesWithCeres: negative variable id");
      size = std::max(size, v + 1);
    }
  }
  std::vector<double> x(static_cast<size_t>(size), 0.0);
  std::vector<char> used(static_cast<size_t>(size), 0);
  ceres::Problem problem;
  for (const TreemapLeaf& leaf : leaves) {
    if (leaf.a.rows() == 0) continue;
    std::vector<double*> blocks;
    for (int v : leaf.variables) {
      blocks.push_back(&x[static_cast<size_t>(v)]);
      used[static_cast<size_t>(v)] = 1;
    }
    problem.AddResidualBlock(new LinearLeafCost(leaf), nullptr, blocks);
  }

  ceres::Solver::Options solver;
  solver.minimizer_type = ceres::TRUST_REGION;
  solver.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  // A huge initial radius makes the first LM step the Gauss-Newton step, which solves a linear problem.
  solver.initial_trust_region_radius = 1e16;
  solver.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  solver.max_num_iterations = options.max_iterations;
  solver.function_tolerance = 1e-16;
  solver.gradient_tolerance = 1e-16;
  solver.parameter_tolerance = 1e-16;
  solver.num_threads = options.num_threads;
  solver.logging_type = ceres::SILENT;
  solver.minimizer_progress_to_stdout = false;
  if (std::string why; !solver.IsValid(&why)) throw std::runtime_error("SolveLeavesWithCeres: " + why);

  LinearSolveResult& result = *out;
  result = {};
  result.estimate = Eigen::VectorXd::Constant(size, std::numeric_limits<double>::quiet_NaN());
  if (problem.NumResidualBlocks() > 0) {
    ceres::Solver::Summary summary;
    ceres::Solve(solver, &problem, &summary);
    result.minimum_cost = 2.0 * summary.final_cost;
    result.iterations = static_cast<int>(summary.iterations.size()) - 1;
    result.converged = summary.termination_type == ceres::CONVERGENCE;
    result.termination = summary.message;
  }
  for (int v = 0; v < size; ++v) {
    if (used[static_cast<size_t>(v)]) result.estimate[v] = x[static_cast<size_t>(v)];
  }
}

}  // namespace
}  // namespace loopbench::internal

LOOPBENCH_EXPORT int loopbench_ceres_abi() { return loopbench::internal::kCeresModuleAbi; }

LOOPBENCH_EXPORT void loopbench_ceres_solve(const loopbench::GroundTruthOptions& options,
                                            loopbench::Problem2D* problem,
                                            loopbench::internal::CeresRun* run) {
  loopbench::internal::Solve(options, problem, run);
}

LOOPBENCH_EXPORT void loopbench_ceres_solve_leaves(const std::vector<loopbench::TreemapLeaf>& leaves,
                                                   const loopbench::LinearSolveOptions& options,
                                                   loopbench::LinearSolveResult* result) {
  loopbench::internal::SolveLeaves(leaves, options, result);
}
