#include "loopbench/ceres/ground_truth.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "ceres/ceres_module.h"
#include "loopbench/model/chi2.h"
#include "loopbench/model/invalid.h"

namespace loopbench {
namespace {

// Final chi2 values closer than this (absolute) are the same minimum even when the best is ~0, as on a
// noise-free problem, where the relative test alone would split 1e-25 from 1e-27.
constexpr double kAbsoluteMinimaTolerance = 1e-10;

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

bool IsFiniteNonNegative(double v) { return std::isfinite(v) && v >= 0.0; }

std::string FormatChi2(double chi2) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.10g", chi2);
  return buffer;
}

bool SameMinimum(double chi2, double best, double tolerance) {
  return std::isfinite(chi2) && chi2 <= best * (1.0 + tolerance) + kAbsoluteMinimaTolerance;
}

}  // namespace

std::vector<Initialisation> GroundTruthOptions::Best() {
  return {Initialisation::kFile, Initialisation::kOdometry, Initialisation::kTree, Initialisation::kChordal,
          Initialisation::kIncremental};
}

bool GroundTruthOptions::IsValid(std::string* error) const {
  if (initialisations.empty()) return Invalid(error, "no initialisations given");
  if (max_iterations < 1) return Invalid(error, "max_iterations must be at least 1");
  if (!IsFiniteNonNegative(function_tolerance))
    return Invalid(error, "function_tolerance must be finite and >= 0");
  if (!IsFiniteNonNegative(gradient_tolerance))
    return Invalid(error, "gradient_tolerance must be finite and >= 0");
  if (!IsFiniteNonNegative(parameter_tolerance))
    return Invalid(error, "parameter_tolerance must be finite and >= 0");
  if (!IsFiniteNonNegative(minima_tolerance))
    return Invalid(error, "minima_tolerance must be finite and >= 0");
  if (num_threads < 1) return Invalid(error, "num_threads must be at least 1");
  return incremental.IsValid(error);
}

std::string GroundTruthSummary::BriefReport() const {
  std::string report;
  char line[256];
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const GroundTruthRun& run = runs[k];
    std::snprintf(line, sizeof(line), "%s%-11s chi2 %.10g -> %.10g, %d iterations, %.3f s, %s: ",
                  static_cast<int>(k) == best_run ? "* " : "  ",
                  std::string(ToString(run.initialisation)).c_str(), run.initial_chi2, run.final_chi2,
                  run.iterations, run.seconds, run.converged ? "converged" : "not converged");
    report += line;
    report += run.termination;
    report += '\n';
  }
  if (best_run < 0 || runs.empty()) return report + "no runs\n";
  const auto append_best = [this](std::string* text) {
    text->append(" (best: ").append(ToString(best().initialisation));
    text->append(", chi2 ").append(FormatChi2(best().final_chi2)).append(")\n");
  };
  if (!distinct_minima) {
    report += runs.size() == 1 ? "one start" : "all starts reached the same minimum";
    append_best(&report);
    return report;
  }
  report += "starts ended in different minima:";
  for (const GroundTruthRun& run : runs) {
    report.append(" ").append(ToString(run.initialisation)).append(" ").append(FormatChi2(run.final_chi2));
  }
  append_best(&report);
  return report;
}

GroundTruthSummary SolveGroundTruth(const GroundTruthOptions& options, Problem2D* problem) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument("SolveGroundTruth: " + error);
  const internal::CeresModule& ceres = internal::LoadCeresModule();

  const auto all_start = std::chrono::steady_clock::now();
  GroundTruthSummary summary;
  std::optional<Problem2D> best;
  for (Initialisation init : options.initialisations) {
    const auto start = std::chrono::steady_clock::now();
    Problem2D candidate = *problem;
    GroundTruthRun run;
    InitialiseStart(init, options.incremental, &candidate, &run.start);
    run.initialisation = init;
    run.initial_chi2 = Chi2(candidate);

    internal::CeresRun ceres_run;
    ceres.solve(options, &candidate, &ceres_run);
    // chi2 = sum e^T Omega e = 2 * Ceres' cost (ground_truth_test checks this).
    run.final_chi2 = Chi2(candidate);
    run.iterations = ceres_run.iterations;
    run.converged = ceres_run.converged;
    run.termination = std::move(ceres_run.termination);
    run.seconds = SecondsSince(start);

    // Lowest final chi2 wins; ties go to the earlier run; a non-finite chi2 never wins over a finite one.
    const bool better = summary.best_run < 0 ||
                        (std::isfinite(run.final_chi2) && !(summary.best().final_chi2 <= run.final_chi2));
    summary.runs.push_back(run);
    if (better) {
      summary.best_run = static_cast<int>(summary.runs.size()) - 1;
      best = std::move(candidate);
    }
  }

  const double best_chi2 = summary.best().final_chi2;
  for (const GroundTruthRun& run : summary.runs) {
    if (!SameMinimum(run.final_chi2, best_chi2, options.minima_tolerance)) summary.distinct_minima = true;
  }
  for (std::size_t p = 0; p < problem->poses.size(); ++p) {
    problem->poses[p].estimate = best->poses[p].estimate;
  }
  for (std::size_t l = 0; l < problem->points.size(); ++l) {
    problem->points[l].estimate = best->points[l].estimate;
  }
  summary.seconds = SecondsSince(all_start);
  return summary;
}

}  // namespace loopbench
