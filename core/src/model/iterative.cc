#include "loopbench/model/iterative.h"

#include <nlohmann/json.hpp>
#include <sstream>

#include "loopbench/model/invalid.h"
#include "loopbench/report/json_fields.h"

namespace loopbench {

bool StoppingRule::IsValid(std::string* error) const {
  if (max_iterations < 0) return Invalid(error, "max_iterations must be non-negative");
  if (!(max_seconds >= 0.0)) return Invalid(error, "max_seconds must be non-negative");
  if (!(relative_decrease >= 0.0 && relative_decrease < 1.0))
    return Invalid(error, "relative_decrease must be in [0, 1)");
  if (min_iterations < 0) return Invalid(error, "min_iterations must be non-negative");
  return true;
}

std::string IterativeSummary::BriefReport() const {
  std::ostringstream out;
  out.precision(10);
  out << engine << ": chi2 " << initial_chi2 << " -> " << final_chi2 << " in " << iterations
      << " iterations, " << seconds << " s (" << stop_reason << ")";
  return out.str();
}

void to_json(nlohmann::json& j, const TracePoint& p) {
  j = {{"iteration", p.iteration}, {"seconds", p.seconds}, {"chi2", p.chi2}};
}

LOOPBENCH_JSON_FIELDS(StoppingRule, max_iterations, max_seconds, relative_decrease)
LOOPBENCH_JSON_FIELDS(IterativeSummary, engine, iterations, seconds, initial_chi2, final_chi2, converged,
                      stop_reason, trace)

nlohmann::json ToJson(const StoppingRule& rule) { return rule; }
nlohmann::json ToJson(const IterativeSummary& s) { return s; }

}  // namespace loopbench
