#include <nlohmann/json.hpp>
#include <string>

#include "loopbench/ceres/ground_truth.h"
#include "loopbench/report/json_fields.h"

namespace loopbench {

LOOPBENCH_JSON_FIELDS(GroundTruthRun, initial_chi2, final_chi2, iterations, seconds, converged, termination)
LOOPBENCH_JSON_FIELDS(GroundTruthOptions, max_iterations, function_tolerance, gradient_tolerance,
                      parameter_tolerance, minima_tolerance, num_threads)

namespace {

nlohmann::json ToJson(const GroundTruthRun& run) {
  nlohmann::json json = run;
  json["init"] = std::string(ToString(run.initialisation));
  if (run.initialisation == Initialisation::kIncremental) json["start"] = ToJson(run.start);
  return json;
}

}  // namespace

nlohmann::json ToJson(const GroundTruthOptions& options) {
  nlohmann::json inits = nlohmann::json::array();
  for (Initialisation init : options.initialisations) inits.push_back(std::string(ToString(init)));
  nlohmann::json json = options;
  json["initialisations"] = inits;
  json["incremental"] = ToJson(options.incremental);
  return json;
}

// The top-level chi2, iterations and converged are the best run's; "seconds" is the wall time of all runs.
nlohmann::json ToJson(const GroundTruthSummary& summary) {
  nlohmann::json runs = nlohmann::json::array();
  for (const GroundTruthRun& run : summary.runs) runs.push_back(ToJson(run));
  nlohmann::json json = {
      {"runs", runs}, {"seconds", summary.seconds}, {"distinct_minima", summary.distinct_minima}};
  const bool has_best = summary.best_run >= 0 && summary.best_run < static_cast<int>(summary.runs.size());
  if (has_best) {
    const GroundTruthRun& best = summary.best();
    json["best_init"] = std::string(ToString(best.initialisation));
    json["initial_chi2"] = best.initial_chi2;
    json["final_chi2"] = best.final_chi2;
    json["iterations"] = best.iterations;
    json["converged"] = best.converged;
  } else {
    for (const char* key : {"best_init", "initial_chi2", "final_chi2", "iterations", "converged"}) {
      json[key] = nullptr;
    }
  }
  return json;
}

}  // namespace loopbench
