// SolveSgdIncremental: a batch problem replayed through SgdIncremental in pose id order, with each step
// timed; the options' checks and the JSON of options and summary.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "loopbench/model/chi2.h"
#include "loopbench/report/json_fields.h"
#include "loopbench/sgd/incremental.h"

namespace loopbench {
namespace {

void WriteBack(const SgdIncremental& sgd, Problem2D* problem) {
  const std::vector<SE2> poses = sgd.Poses();
  for (size_t r = 0; r < poses.size(); ++r)
    problem->poses[static_cast<size_t>(sgd.ids()[r])].estimate = poses[r];
}

double Since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

bool SgdIncrementalOptions::IsValid(std::string* error) const {
  const char* why = nullptr;
  if (updates_per_step < 0) why = "updates_per_step must be >= 0";
  if (relaxations_per_step < 0) why = "relaxations_per_step must be >= 0";
  if (!(relaxation > 0 && relaxation <= 2)) why = "relaxation must be in (0, 2]";
  if (!(volatile_sigmas >= 0) || !std::isfinite(volatile_sigmas))
    why = "volatile_sigmas must be finite, >= 0";
  if (!(decay >= 0) || !std::isfinite(decay)) why = "decay must be finite, >= 0";
  if (final_passes < 0) why = "final_passes must be >= 0";
  if (why && error) *error = why;
  return why == nullptr;
}

SgdIncrementalSummary SolveSgdIncremental(const SgdIncrementalOptions& options, Problem2D* problem) {
  SgdIncremental sgd(options);  // checks the options
  if (problem->poses.empty()) throw std::invalid_argument("SolveSgdIncremental: the problem has no poses");
  if (!problem->points.empty() || !problem->observations.empty()) {
    throw std::invalid_argument("SolveSgdIncremental: pose graphs only (the problem has points)");
  }
  const std::vector<int> gauge = problem->GaugePoses();
  if (gauge.size() > 1 || !problem->fixed_points.empty()) {
    throw std::invalid_argument("SolveSgdIncremental: the gauge must be one pose (several vertices fixed)");
  }
  const SE2 gauge_before = gauge.empty() ? SE2() : problem->poses[gauge.front()].estimate;

  SgdIncrementalSummary s;
  s.initial_chi2 = Chi2(*problem);
  ProblemStepSource steps(*problem);
  for (Step step; steps.Next(&step);) {
    const auto t0 = std::chrono::steady_clock::now();
    sgd.Apply(step);
    const double dt = Since(t0);
    s.step_seconds += dt;
    if (dt > s.max_step_seconds) s.max_step_seconds = dt, s.slowest_step = s.steps;
    s.max_updates_in_a_step = std::max(s.max_updates_in_a_step, sgd.last_step_updates());
    s.max_increments_in_a_step = std::max(s.max_increments_in_a_step, sgd.last_step_increments());
    s.constraints += static_cast<int>(step.links.size());
    if (options.step_observer) options.step_observer(sgd, s.steps);
    ++s.steps;
  }
  s.updates = sgd.updates();
  s.increments_touched = sgd.increments_touched();
  s.relaxations = sgd.relaxations();
  s.mean_step_seconds = s.steps ? s.step_seconds / s.steps : 0.0;
  WriteBack(sgd, problem);
  s.incremental_chi2 = Chi2(*problem);
  const auto t0 = std::chrono::steady_clock::now();
  sgd.Refine(options.final_passes);
  s.final_pass_seconds = Since(t0);
  s.final_passes = options.final_passes;
  s.seconds = s.step_seconds + s.final_pass_seconds;
  WriteBack(sgd, problem);
  // The stream's root is the first pose; a gauge elsewhere keeps its estimate by a rigid move (chi2 is
  // invariant to it up to rounding, so it is recomputed).
  if (!gauge.empty()) {
    const SE2 correction = gauge_before * Inverse(problem->poses[gauge.front()].estimate);
    for (PoseVertex& v : problem->poses) v.estimate = correction * v.estimate;
  }
  s.final_chi2 = Chi2(*problem);
  return s;
}

LOOPBENCH_JSON_FIELDS(SgdIncrementalOptions, updates_per_step, relaxations_per_step, relaxation, decay,
                      volatile_sigmas, final_passes)

nlohmann::json ToJson(const SgdIncrementalOptions& o) { return o; }

LOOPBENCH_JSON_FIELDS(SgdIncrementalSummary, steps, constraints, updates, max_updates_in_a_step,
                      increments_touched, max_increments_in_a_step, relaxations, final_passes, step_seconds,
                      mean_step_seconds, max_step_seconds, slowest_step, final_pass_seconds, seconds,
                      initial_chi2, incremental_chi2, final_chi2)

nlohmann::json ToJson(const SgdIncrementalSummary& s) { return s; }

}  // namespace loopbench
