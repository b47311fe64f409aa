#pragma once

// The "give me the optimum" engine: Olson's SGD from the given start for a budget fixed by a stated rule,
// then Gauss-Newton/LM (gn) to convergence. SGD is robust to poor starts (it leaves the basins where
// Newton's method stalls) but slow at the end; gn is fast at the end. The rule: SGD passes until one lowers
// chi2 by less than sgd.stopping.relative_decrease (5 %), with at least sgd.stopping.min_iterations (20)
// and at most sgd.stopping.max_iterations (300) passes. Landmark problems: SGD on the lumped pose graph,
// the points recomputed (sgd/lumped.h), then gn on the full problem. A gauge of several vertices (SGD needs
// one pose): gn alone. Then a goodness-of-fit check: under the model, chi2 at the optimum follows a
// chi-square law with r = (residual scalars - estimated scalars) degrees of freedom; when the minimum found
// lies more than fit_sigmas standard deviations sqrt(2r) above r, it is taken for a local minimum, gn is run
// again from the chordal start, and the lower of the two is kept. Measurements behind the defaults:
// docs/gauss_newton.md.

#include <nlohmann/json_fwd.hpp>
#include <string>

#include "loopbench/gn/gauss_newton.h"
#include "loopbench/model/problem2d.h"
#include "loopbench/sgd/olson.h"

namespace loopbench {

struct AutoOptions {
  AutoOptions();
  SgdOptions sgd;           // its stopping rule is the budget (defaults: see AutoOptions())
  GaussNewtonOptions gn;    // to convergence
  double fit_sigmas = 3.0;  // the goodness-of-fit threshold; 0 turns the chordal retry off

  bool IsValid(std::string* error) const;
};

struct AutoSummary {
  int sgd_iterations = 0;
  double sgd_seconds = 0.0;     // including the chi2 evaluations that the budget rule needs
  double sgd_final_chi2 = 0.0;  // of the problem after SGD (points recomputed)
  std::string sgd_skipped;      // why SGD did not run, or empty
  GaussNewtonSummary gn;
  // The goodness-of-fit check (redundancy r and chi2 threshold r + fit_sigmas sqrt(2r)), and the retry
  // from the chordal start when the first minimum was above it.
  int redundancy = 0;
  double fit_threshold = 0.0;
  bool retried = false;
  double retry_chi2 = 0.0;   // gn's minimum from the chordal start
  bool retry_kept = false;   // it was lower, and is the result
  std::string retry_failed;  // why the retry could not run, or empty
  double seconds = 0.0;      // both phases
  double initial_chi2 = 0.0;
  double final_chi2 = 0.0;
  bool converged = false;         // gn's
  std::vector<TracePoint> trace;  // SGD's passes, then gn's accepted steps (iterations numbered on)
};

AutoSummary SolveAuto(const AutoOptions& options, Problem2D* problem);

nlohmann::json ToJson(const AutoOptions& options);
nlohmann::json ToJson(const AutoSummary& summary);

}  // namespace loopbench
