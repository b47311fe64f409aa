#pragma once

// What every iterative batch engine (SGD, Gauss-Seidel, MLR) shares: a stopping rule, a per-iteration trace
// and a summary, so that experiments and reports compare like with like.

#include <functional>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

namespace loopbench {

struct TracePoint;

struct StoppingRule {
  // Stop after this many iterations (sweeps, cycles, passes).
  int max_iterations = 100;
  // Stop once the engine's own time exceeds this many seconds (0: no time budget).
  double max_seconds = 0.0;
  // Stop when an iteration lowers chi2 by less than this fraction of the previous chi2 (0: never). Needs
  // chi2 each iteration, which is evaluated outside the timed part.
  double relative_decrease = 0.0;
  // The relative_decrease test applies from this iteration on (0 or 1: from the first).
  int min_iterations = 0;
  // Not a stopping criterion, but carried here so that every engine passes it on unchanged: called with
  // the start's trace row and after each iteration's, outside the timed part, while the engine's problem
  // holds that iteration's estimate (video frames, snapshots at a time budget). Empty: not called.
  std::function<void(const TracePoint&)> observer;

  bool IsValid(std::string* error) const;
};

// One row per iteration; row 0 is the start (iteration 0, 0 seconds).
struct TracePoint {
  int iteration = 0;
  double seconds = 0.0;  // engine time so far, excluding the chi2 evaluations made for this trace
  double chi2 = 0.0;
};

struct IterativeSummary {
  std::string engine;
  int iterations = 0;
  double seconds = 0.0;  // engine time, as in the trace
  double initial_chi2 = 0.0;
  double final_chi2 = 0.0;
  bool converged = false;   // stopped by relative_decrease (not by a budget)
  std::string stop_reason;  // "max_iterations", "max_seconds", "relative_decrease"
  std::vector<TracePoint> trace;

  std::string BriefReport() const;
};

// Runs `iterate` (one iteration of an engine, which returns nothing) under `rule`, timing only `iterate` and
// evaluating `chi2` after each one for the trace and the stopping rule.
template <typename Iterate, typename Chi2>
IterativeSummary RunIterations(const std::string& engine, const StoppingRule& rule, Iterate&& iterate,
                               Chi2&& chi2);

nlohmann::json ToJson(const StoppingRule& rule);
nlohmann::json ToJson(const IterativeSummary& summary);
void to_json(nlohmann::json& j, const TracePoint& point);  // {iteration, seconds, chi2}: a trace's row

}  // namespace loopbench

#include "loopbench/model/iterative_impl.h"
