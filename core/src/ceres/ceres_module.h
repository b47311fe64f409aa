#pragma once

// The interface between loopbench::core and its Ceres module, libloopbench_ceres.so: core dlopen()s it on the
// first Ceres solve (module/module_loader.h), so that programs and commands that never call Ceres do not
// load Ceres' libraries (glog, gflags, SuiteSparse, LAPACK and BLAS, gfortran, OpenMP) at start-up. Both
// sides are built from this tree by one compiler, so C++ types and exceptions cross the boundary;
// kCeresModuleAbi changes whenever these types or signatures do.

#include <string>
#include <vector>

#include "loopbench/ceres/ground_truth.h"
#include "loopbench/ceres/linear_solve.h"

namespace loopbench::internal {

inline constexpr int kCeresModuleAbi = 1;

// One Levenberg-Marquardt run (ground_truth.h): its iterations, whether it converged, Ceres' message.
struct CeresRun {
  int iterations = 0;
  bool converged = false;
  std::string termination;
};

// Entry points, extern "C" in the module, looked up by these names. Both throw as the functions they serve.
// Solves *problem from its estimates with the solver of `options` and leaves the result there.
using CeresSolveFn = void (*)(const GroundTruthOptions& options, Problem2D* problem, CeresRun* run);
// SolveLeavesWithCeres's work (linear_solve.h).
using CeresSolveLeavesFn = void (*)(const std::vector<TreemapLeaf>& leaves, const LinearSolveOptions& options,
                                    LinearSolveResult* result);

// The module's entry points, loaded once per process; throws std::runtime_error naming every path tried
// when the module cannot be loaded.
struct CeresModule {
  CeresSolveFn solve = nullptr;
  CeresSolveLeavesFn solve_leaves = nullptr;
};
const CeresModule& LoadCeresModule();

}  // namespace loopbench::internal

#define LOOPBENCH_CERES_ABI_SYMBOL "loopbench_ceres_abi"
#define LOOPBENCH_CERES_SOLVE_SYMBOL "loopbench_ceres_solve"
#define LOOPBENCH_CERES_SOLVE_LEAVES_SYMBOL "loopbench_ceres_solve_leaves"
