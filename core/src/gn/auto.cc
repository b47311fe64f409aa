#include "loopbench/gn/auto.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "loopbench/model/chi2.h"
#include "loopbench/model/initialise.h"
#include "loopbench/sgd/lumped.h"

namespace loopbench {
namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// SGD under the budget rule; on a landmark problem on the lumped pose graph, then the points recomputed.
IterativeSummary RunSgd(const SgdOptions& options, Problem2D* problem) {
  if (problem->points.empty()) return SolveSgd(options, problem);
  LumpedGraph lumped = LumpLandmarks(*problem);
  IterativeSummary s = SolveSgd(options, &lumped.pose_graph);
  for (size_t i = 0; i < problem->poses.size(); ++i)
    problem->poses[i].estimate = lumped.pose_graph.poses[i].estimate;
  RecomputePoints(problem);
  return s;
}

// Residual scalars minus estimated scalars (3 per pose, 2 per point, the gauge excluded).
int Redundancy(const Problem2D& p) {
  const long residuals =
      3L * static_cast<long>(p.edges.size()) + 2L * static_cast<long>(p.observations.size());
  const long unknowns = 3L * static_cast<long>(p.poses.size() - p.GaugePoses().size()) +
                        2L * static_cast<long>(p.points.size() - p.fixed_points.size());
  return static_cast<int>(std::max(0L, residuals - unknowns));
}

// gn from the chordal start on a copy; the copy's estimate replaces the problem's when its chi2 is lower.
void RetryFromChordal(const AutoOptions& options, Problem2D* problem, AutoSummary* s) {
  s->retried = true;
  Problem2D other = *problem;
  try {
    Initialise(Initialisation::kChordal, &other);
    const GaussNewtonSummary gn = SolveGaussNewton(options.gn, &other);
    s->retry_chi2 = gn.final_chi2;
    if (gn.final_chi2 < s->final_chi2) {
      *problem = std::move(other);
      s->gn = gn;
      s->final_chi2 = gn.final_chi2;
      s->converged = gn.converged;
      s->retry_kept = true;
    }
  } catch (const std::exception& e) {
    s->retry_failed = e.what();
  }
}

}  // namespace

AutoOptions::AutoOptions() {
  sgd.stopping.min_iterations = 20;
  sgd.stopping.max_iterations = 300;
  sgd.stopping.relative_decrease = 0.05;
  gn.max_iterations = 2000;
}

bool AutoOptions::IsValid(std::string* error) const {
  if (!sgd.IsValid(error) || !gn.IsValid(error)) return false;
  if (sgd.stopping.max_seconds > 0.0) {
    if (error != nullptr) *error = "the SGD budget is a pass count and a chi2 drop, not a time";
    return false;
  }
  if (!(fit_sigmas >= 0.0) || !std::isfinite(fit_sigmas)) {
    if (error != nullptr) *error = "fit_sigmas must be finite and non-negative";
    return false;
  }
  return true;
}

AutoSummary SolveAuto(const AutoOptions& options, Problem2D* problem) {
  if (std::string why; !options.IsValid(&why)) throw std::invalid_argument("SolveAuto: " + why);
  const auto start = Clock::now();
  AutoSummary s;
  s.initial_chi2 = Chi2(*problem);
  if (problem->GaugePoses().size() != 1 || !problem->fixed_points.empty()) {
    s.sgd_skipped = "the gauge is not one pose";
  } else if (options.sgd.stopping.max_iterations == 0) {
    s.sgd_skipped = "no SGD passes asked for";
  } else {
    const IterativeSummary sgd = RunSgd(options.sgd, problem);
    s.sgd_iterations = sgd.iterations;
    s.sgd_seconds = Since(start);
    s.trace = sgd.trace;
  }
  s.sgd_final_chi2 = s.sgd_skipped.empty() ? Chi2(*problem) : s.initial_chi2;
  if (s.trace.empty()) s.trace.push_back({0, 0.0, s.initial_chi2});
  s.gn = SolveGaussNewton(options.gn, problem);
  const double sgd_seconds = Since(start) - s.gn.seconds;
  for (size_t k = 1; k < s.gn.trace.size(); ++k) {
    const TracePoint& t = s.gn.trace[k];
    s.trace.push_back({s.sgd_iterations + t.iteration, sgd_seconds + t.seconds, t.chi2});
  }
  s.final_chi2 = s.gn.final_chi2;
  s.converged = s.gn.converged;
  s.redundancy = Redundancy(*problem);
  s.fit_threshold = s.redundancy + options.fit_sigmas * std::sqrt(2.0 * s.redundancy);
  if (options.fit_sigmas > 0.0 && s.redundancy > 0 && s.final_chi2 > s.fit_threshold)
    RetryFromChordal(options, problem, &s);
  s.seconds = Since(start);
  return s;
}

nlohmann::json ToJson(const AutoOptions& o) {
  return {{"sgd",
           {{"max_iterations", o.sgd.stopping.max_iterations},
            {"relative_decrease", o.sgd.stopping.relative_decrease},
            {"min_iterations", o.sgd.stopping.min_iterations},
            {"order", o.sgd.order == SgdOptions::Order::kShuffled ? "shuffled" : "file"},
            {"seed", o.sgd.seed}}},
          {"gn", ToJson(o.gn)},
          {"fit_sigmas", o.fit_sigmas}};
}

nlohmann::json ToJson(const AutoSummary& s) {
  nlohmann::json gn = ToJson(s.gn);
  gn.erase("trace");
  return {
      {"sgd",
       {{"iterations", s.sgd_iterations},
        {"seconds", s.sgd_seconds},
        {"final_chi2", s.sgd_final_chi2},
        {"skipped", s.sgd_skipped.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.sgd_skipped)}}},
      {"gn", gn},
      {"fit",
       {{"redundancy", s.redundancy},
        {"threshold", s.fit_threshold},
        {"retried_from_chordal", s.retried},
        {"retry_chi2",
         s.retried && s.retry_failed.empty() ? nlohmann::json(s.retry_chi2) : nlohmann::json(nullptr)},
        {"retry_kept", s.retry_kept},
        {"retry_failed", s.retry_failed.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.retry_failed)}}},
      {"seconds", s.seconds},
      {"initial_chi2", s.initial_chi2},
      {"final_chi2", s.final_chi2},
      {"converged", s.converged}};
}

}  // namespace loopbench
