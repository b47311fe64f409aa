#pragma once

// Gauss-Newton / Levenberg-Marquardt for 2-D pose graphs and landmark problems, minimising exactly
// loopbench's chi2 (model/chi2.h, errors of model/residuals.h) with the parameterisation of the Ceres ground
// truth: poses (x, y, theta) updated additively with theta wrapped (NormalizeAngle), points (x, y); the gauge
// (Problem2D::GaugePoses and fixed points) held constant. The normal equations are assembled directly into
// the lower triangle of a compressed-column matrix whose pattern, fill-reducing block order and CHOLMOD
// symbolic analysis are computed once; each iteration refills the values and refactorises (CHOLMOD
// Cholesky, simplicial or supernodal). Method and measurements: docs/gauss_newton.md.

#include <functional>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "loopbench/model/iterative.h"
#include "loopbench/model/problem2d.h"

namespace loopbench {

struct GaussNewtonOptions {
  // Accepted or rejected steps (each costs one factorisation), at most. Gauss-Newton needs a handful from
  // a good start; Levenberg-Marquardt from a poor one can need hundreds (Intel from its odometry: ~600).
  int max_iterations = 2000;
  // Converged when an accepted step lowers chi2 by less than this fraction of chi2, or when a step's
  // max-norm is below step_tolerance * (1 + max-norm of the state).
  double function_tolerance = 1e-12;
  double step_tolerance = 1e-12;
  // Levenberg-Marquardt fallback: 0 starts as pure Gauss-Newton; a step that raises chi2 (or a matrix that
  // is not positive-definite) switches on the damping H + lambda * D, D = diag(H), starting at
  // initial_lambda, and Nielsen's rule adapts it from then on.
  double initial_lambda = 1e-4;
  double max_lambda = 1e16;  // stop ("damping exhausted") beyond this
  // CHOLMOD's supernodal factorisation instead of its simplicial one. Off by default: on pose graphs the
  // supernodes are small and the simplicial factorisation measured 2-3x faster here (docs/gauss_newton.md).
  bool supernodal = false;
  // Called after each accepted step (outside the timed part), as the iterative engines' observer.
  std::function<void(const TracePoint&)> observer;

  bool IsValid(std::string* error) const;
};

struct GaussNewtonSummary {
  int iterations = 0;  // factorisations: accepted + rejected steps
  int accepted_steps = 0;
  int rejected_steps = 0;  // raised chi2 or not positive-definite, retried with more damping
  double seconds = 0.0;    // everything: setup, iterations, writing the estimate back
  double initial_chi2 = 0.0;
  double final_chi2 = 0.0;
  bool converged = false;
  std::string stop_reason;  // "function_tolerance", "step_tolerance", "max_iterations", "damping_exhausted",
                            // "no_variables"
  double final_lambda = 0.0;
  // Sizes and per-phase time (seconds).
  int variables = 0;
  long long nonzeros = 0;         // lower triangle of H
  long long factor_nonzeros = 0;  // of L
  bool supernodal = false;
  double setup_seconds = 0.0;     // pattern + symbolic analysis
  double assembly_seconds = 0.0;  // errors, Jacobians, H and g
  double factor_seconds = 0.0;    // numeric factorisation
  double solve_seconds = 0.0;     // triangular solves
  double evaluate_seconds = 0.0;  // chi2 at trial steps
  std::vector<TracePoint> trace;  // row 0: the start; then one row per accepted step

  std::string BriefReport() const;
};

// Leaves the result in *problem. Throws std::invalid_argument for invalid options or a malformed problem
// (vertex indices out of range), InputError (file, line: model/validate.h's ValidateChi2) when chi2 at the
// start is not finite; the problem should be valid (model/validate.h).
GaussNewtonSummary SolveGaussNewton(const GaussNewtonOptions& options, Problem2D* problem);

nlohmann::json ToJson(const GaussNewtonOptions& options);
nlohmann::json ToJson(const GaussNewtonSummary& summary);

}  // namespace loopbench
