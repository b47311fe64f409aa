// The engine harness: a small g2o problem through every engine that takes it, a few iterations each, so
// that one input takes well under 50 ms (Release, ASan). An engine may refuse a problem it does not take
// (std::invalid_argument, as RunEngine documents) or one whose magnitudes it cannot compute (InputError);
// a result must have a finite chi2 that is the problem's.

#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>
#include <string>

#include "harness.h"
#include "loopbench/engine/registry.h"
#include "loopbench/io/g2o.h"
#include "loopbench/model/chi2.h"
#include "loopbench/model/input_error.h"

namespace loopbench::fuzz {
namespace {

constexpr std::size_t kMaxBytes = 4096;
constexpr std::size_t kMaxVertices = 24;
constexpr std::size_t kMaxEdges = 48;

EngineOptions SmallRunOptions() {
  EngineOptions options;
  StoppingRule stopping;
  stopping.max_iterations = 5;
  options.SetStopping(stopping);
  options.ceres.max_iterations = 10;
  // gn's default of 2000 steps on a problem it descends slowly is far above the aim (a libFuzzer timeout on
  // a loaded machine, tests/corpus/engines/gn_default_iterations_timeout); auto runs SGD, then gn.
  options.gn.max_iterations = 10;
  options.auto_sgd_gn.sgd.stopping.min_iterations = 2;
  options.auto_sgd_gn.sgd.stopping.max_iterations = 5;
  options.auto_sgd_gn.gn.max_iterations = 10;
  return options;
}

void RunOne(const EngineInfo& info, const EngineOptions& options, Problem2D problem) {
  EngineSummary summary;
  try {
    summary = RunEngine(info.name, options, &problem);
  } catch (const InputError&) {
    return;
  } catch (const std::invalid_argument&) {
    return;
  }
  if (!std::isfinite(summary.final_chi2) || summary.final_chi2 != Chi2(problem)) {
    std::ostringstream what;
    what << std::setprecision(17) << "engine '" << info.name << "' reported chi2 " << summary.final_chi2
         << " for a problem whose chi2 is " << Chi2(problem);
    throw HarnessFailure(what.str());
  }
}

}  // namespace

void FuzzEngines(const std::uint8_t* data, std::size_t size) {
  if (size > kMaxBytes) return;
  Problem2D problem;
  try {
    std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
    problem = ReadG2o(in, "fuzz.g2o");
  } catch (const InputError&) {
    return;
  }
  if (problem.poses.size() + problem.points.size() > kMaxVertices ||
      problem.edges.size() + problem.observations.size() > kMaxEdges) {
    return;
  }
  static const EngineOptions options = SmallRunOptions();
  for (const EngineInfo& info : Engines()) RunOne(info, options, problem);
}

}  // namespace loopbench::fuzz
