#include "loopbench/model/iterative.h"

#include <nlohmann/json.hpp>
#include <sstream>

namespace loopbench {

bool StoppingRule::IsValid(std::string* error) const {
  auto fail = [error](const char* why) {
    if (error) *error = why;
    return false;
  };
  if (max_iterations < 0) return fail("max_iterations must be non-negative");
  if (!(max_seconds >= 0.0)) return fail("max_seconds must be non-negative");
  if (!(relative_decrease >= 0.0 && relative_decrease < 1.0))
    return fail("relative_decrease must be in [0, 1)");
  if (min_iterations < 0) return fail("min_iterations must be non-negative");
  return true;
}

std::string IterativeSummary::BriefReport() const {
  std::ostringstream out;
  out.precision(10);
  out << engine << ": chi2 " << initial_chi2 << " -> " << final_chi2 << " in " << iterations
      << " iterations, " << seconds << " s (" << stop_reason << ")";
  return out.str();
}

nlohmann::json ToJson(const StoppingRule& rule) {
  return {{"max_iterations", rule.max_iterations},
          {"max_seconds", rule.max_seconds},
          {"relative_decrease", rule.relative_decrease}};
}

nlohmann::json ToJson(const IterativeSummary& s) {
  nlohmann::json trace = nlohmann::json::array();
  for (const TracePoint& p : s.trace)
    trace.push_back({{"iteration", p.iteration}, {"seconds", p.seconds}, {"chi2", p.chi2}});
  return {{"engine", s.engine},           {"iterations", s.iterations},
          {"seconds", s.seconds},         {"initial_chi2", s.initial_chi2},
          {"final_chi2", s.final_chi2},   {"converged", s.converged},
          {"stop_reason", s.stop_reason}, {"trace", trace}};
}

}  // namespace loopbench
