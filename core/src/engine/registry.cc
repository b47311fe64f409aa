#include "loopbench/engine/registry.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "loopbench/model/chi2.h"
#include "loopbench/model/input_error.h"
#include "loopbench/model/step.h"
#include "loopbench/sgd/lumped.h"

namespace loopbench {
namespace {

using nlohmann::json;

const std::vector<std::string> kIterativeOptions = {
    "--init",  "--iterations", "--seconds", "--relative-decrease",
    "--trace", "--frames",     "--every",   "--polish"};

const std::vector<std::string> kTreemapOptions = {"--window",
                                                  "--sparsify",
                                                  "--filter-revisits",
                                                  "--settle-steps",
                                                  "--relinearize",
                                                  "--relinearize-threshold",
                                                  "--relinearize-error",
                                                  "--relinearize-max-drift",
                                                  "--relinearize-max-leaves",
                                                  "--relinearize-rounds",
                                                  "--rotate-joined",
                                                  "--rotate-max-leaves",
                                                  "--rotate-checks",
                                                  "--marginalize-poses",
                                                  "--storage",
                                                  "--trace",
                                                  "--frames",
                                                  "--every",
                                                  "--truth",
                                                  "--plan",
                                                  "--polish"};

std::vector<std::string> With(std::vector<std::string> base, std::initializer_list<const char*> more) {
  for (const char* m : more) base.push_back(m);
  return base;
}

EngineSummary Summary(const std::string& engine, int iterations, double seconds, double initial_chi2,
                      double final_chi2, bool converged, json details, json options) {
  return {.engine = engine,
          .iterations = iterations,
          .seconds = seconds,
          .initial_chi2 = initial_chi2,
          .final_chi2 = final_chi2,
          .converged = converged,
          .details = std::move(details),
          .options = std::move(options)};
}

EngineSummary FromIterative(const IterativeSummary& s, json options) {
  json details = ToJson(s);
  details.erase("trace");
  EngineSummary out = Summary(s.engine, s.iterations, s.seconds, s.initial_chi2, s.final_chi2, s.converged,
                              std::move(details), std::move(options));
  out.stop_reason = s.stop_reason;
  out.trace = s.trace;
  return out;
}

EngineSummary RunCeres(const GroundTruthOptions& o, Problem2D* problem) {
  const GroundTruthSummary s = SolveGroundTruth(o, problem);
  const GroundTruthRun& best = s.best();
  return Summary("ceres", best.iterations, s.seconds, best.initial_chi2, best.final_chi2, best.converged,
                 ToJson(s), ToJson(o));
}

IterativeSummary RunPoseGraphEngine(const std::string& name, const EngineOptions& o, Problem2D* problem,
                                    json* options) {
  if (name == "sgd") {
    *options = {{"stopping", ToJson(o.sgd.stopping)},
                {"order", o.sgd.order == SgdOptions::Order::kShuffled ? "shuffled" : "file"},
                {"seed", o.sgd.seed},
                {"state", ToString(o.sgd.state)}};
    return SolveSgd(o.sgd, problem);
  }
  if (name == "gauss-seidel") {
    *options = {{"stopping", ToJson(o.gauss_seidel.stopping)}};
    return SolveGaussSeidel(o.gauss_seidel, problem);
  }
  *options = {{"stopping", ToJson(o.mlr.stopping)},
              {"pre_smoothing_sweeps", o.mlr.pre_smoothing_sweeps},
              {"post_smoothing_sweeps", o.mlr.post_smoothing_sweeps},
              {"coarsest_size", o.mlr.coarsest_size}};
  return SolveMlr(o.mlr, problem);
}

// SGD on a landmark problem: the poses of the lumped pose graph, then the points (registry.h).
EngineSummary RunIterative(const std::string& name, const EngineOptions& o, Problem2D* problem) {
  json options;
  if (problem->points.empty()) {
    // Two statements: in one call the copy of `options` could be taken before the engine fills it in.
    const IterativeSummary s = RunPoseGraphEngine(name, o, problem, &options);
    return FromIterative(s, options);
  }
  const double initial_chi2 = Chi2(*problem);
  LumpedGraph lumped = LumpLandmarks(*problem);
  IterativeSummary s = RunPoseGraphEngine(name, o, &lumped.pose_graph, &options);
  for (size_t i = 0; i < problem->poses.size(); ++i)
    problem->poses[i].estimate = lumped.pose_graph.poses[i].estimate;
  RecomputePoints(problem);
  const json lumped_json = {
      {"lumped_edges", lumped.lumped_edges},
      {"skipped_pairs", lumped.skipped_pairs},
      {"initial_chi2", s.initial_chi2},
      {"final_chi2", s.final_chi2},
      {"rule",
       "each observer linked to the previous observer of the landmark; pairs sharing >= 2 landmarks"}};
  s.initial_chi2 = initial_chi2;
  s.final_chi2 = Chi2(*problem);
  EngineSummary out = FromIterative(s, options);
  out.details["lumped"] = lumped_json;
  out.details["trace_chi2_of"] = "the lumped pose graph";
  return out;
}

EngineSummary RunTreemap(const TreemapSolveOptions& o, Problem2D* problem) {
  const TreemapSummary s = SolveTreemap(o, problem);
  EngineSummary out =
      Summary("treemap", s.steps, s.seconds, s.initial_chi2, s.final_chi2, s.converged, ToJson(s), ToJson(o));
  out.step_trace = std::move(out.details["trace"]);
  out.details.erase("trace");
  return out;
}

// A filter (the EKF or the compressed EKF) over the problem's steps (registry.h): the gauge is the first
// pose, known exactly; each pose keeps its estimate right after its own step. The timing covers the steps
// and the final call of `finish` (the CEKF's pending global update), not the chi2 evaluations.
template <typename Filter, typename Options, typename Finish>
EngineSummary RunFilter(const std::string& engine, const Options& o, Problem2D* problem, Finish finish) {
  ProblemStepSource steps(*problem);
  if (!steps.odometry_only()) {
    throw std::invalid_argument("engine '" + engine +
                                "' takes landmark problems with odometry only (no loop closures)");
  }
  const std::vector<int> gauge = problem->GaugePoses();
  if (!problem->fixed_points.empty() || gauge.size() != 1 || gauge.front() != steps.first_pose()) {
    throw std::invalid_argument("engine '" + engine + "' needs the lowest-id pose as the only fixed vertex");
  }
  EngineSummary out;
  out.engine = engine;
  out.initial_chi2 = Chi2(*problem);
  Filter filter(o, problem->poses[static_cast<size_t>(steps.first_pose())].estimate);
  double seconds = 0;
  for (Step step; steps.Next(&step);) {
    const auto t0 = std::chrono::steady_clock::now();
    filter.Apply(step);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    problem->poses[static_cast<size_t>(step.pose)].estimate = filter.pose();
    ++out.iterations;
  }
  const auto t0 = std::chrono::steady_clock::now();
  finish(filter);
  out.seconds = seconds + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (int id : filter.landmark_ids())
    problem->points[static_cast<size_t>(id)].estimate = filter.Landmark(id);
  out.final_chi2 = Chi2(*problem);
  out.details = ToJson(filter.summary());
  out.details["poses"] = "filtered: each pose as estimated right after its own step";
  out.options = ToJson(o);
  return out;
}

EngineSummary RunEkf(const EkfOptions& o, Problem2D* problem) {
  return RunFilter<EkfSlam2D>("ekf", o, problem, [](EkfSlam2D&) {});
}

// With the pending global update applied at the end, so that every landmark holds its final estimate.
EngineSummary RunCekf(const CekfOptions& o, Problem2D* problem) {
  return RunFilter<CekfSlam2D>("cekf", o, problem, [](CekfSlam2D& cekf) { cekf.GlobalUpdate(); });
}

EngineSummary RunGaussNewton(const GaussNewtonOptions& o, Problem2D* problem) {
  GaussNewtonSummary s = SolveGaussNewton(o, problem);
  EngineSummary out =
      Summary("gn", s.iterations, s.seconds, s.initial_chi2, s.final_chi2, s.converged, ToJson(s), ToJson(o));
  out.details.erase("trace");
  out.stop_reason = s.stop_reason;
  out.trace = std::move(s.trace);
  return out;
}

EngineSummary RunAuto(const AutoOptions& o, Problem2D* problem) {
  AutoSummary s = SolveAuto(o, problem);
  EngineSummary out = Summary("auto", s.sgd_iterations + s.gn.iterations, s.seconds, s.initial_chi2,
                              s.final_chi2, s.converged, ToJson(s), ToJson(o));
  out.stop_reason = s.gn.stop_reason;
  out.trace = std::move(s.trace);
  return out;
}

// Olson's online SGD over the problem's steps in pose order (sgd/incremental.h).
EngineSummary RunSgdIncremental(const SgdIncrementalOptions& o, Problem2D* problem) {
  const SgdIncrementalSummary s = SolveSgdIncremental(o, problem);
  return Summary("sgd-incremental", s.steps, s.seconds, s.initial_chi2, s.final_chi2, false, ToJson(s),
                 ToJson(o));
}

void CheckTakes(const EngineInfo& info, const Problem2D& problem) {
  const std::string where = "engine '" + info.name + "': " + problem.source;
  if (!info.landmarks && !problem.points.empty()) throw std::invalid_argument(where + " has landmarks");
  if (!info.pose_graphs && problem.points.empty()) {
    throw std::invalid_argument(where + " has no landmarks (this engine solves landmark problems)");
  }
  if (info.single_pose_gauge && (problem.GaugePoses().size() != 1 || !problem.fixed_points.empty())) {
    throw std::invalid_argument(where + " fixes several vertices; this engine needs a gauge of one pose");
  }
}

// The engine's arithmetic must have stayed finite: a non-finite chi2 or estimate is not a result. The input
// passed the readers' checks (finite chi2 at its estimate), so what overflowed are magnitudes or information
// ratios the engine cannot carry in double precision: bad input for this engine, named with the file.
void CheckFinite(const EngineSummary& s, const Problem2D& problem) {
  const std::string engine = "engine '" + s.engine + "'";
  const std::string hint =
      "; the input's magnitudes or information ratios exceed what it computes in double precision";
  auto fail = [&](const std::string& what) {
    throw InputError(problem.source, 0, engine + " " + what + hint);
  };
  if (!std::isfinite(s.initial_chi2)) fail("started from an estimate whose chi2 is not finite");
  for (const PoseVertex& v : problem.poses) {
    const Vector3 x(v.estimate.x(), v.estimate.y(), v.estimate.theta());
    if (!x.array().isFinite().all())
      fail("left pose " + std::to_string(v.id) + " with a non-finite estimate");
  }
  for (const PointVertex& v : problem.points) {
    if (!v.estimate.array().isFinite().all())
      fail("left point " + std::to_string(v.id) + " with a non-finite estimate");
  }
  if (!std::isfinite(s.final_chi2)) fail("ended with a chi2 that is not finite");
}

EngineSummary Dispatch(const std::string& name, const EngineOptions& options, Problem2D* problem) {
  if (name == "ceres") return RunCeres(options.ceres, problem);
  if (name == "treemap") return RunTreemap(options.treemap, problem);
  if (name == "ekf") return RunEkf(options.ekf, problem);
  if (name == "cekf") return RunCekf(options.cekf, problem);
  if (name == "gn") return RunGaussNewton(options.gn, problem);
  if (name == "auto") return RunAuto(options.auto_sgd_gn, problem);
  if (name == "sgd-incremental") return RunSgdIncremental(options.sgd_incremental, problem);
  return RunIterative(name, options, problem);
}

}  // namespace

void EngineOptions::SetStopping(const StoppingRule& rule) {
  sgd.stopping = rule;
  gauss_seidel.stopping = rule;
  mlr.stopping = rule;
}

std::string EngineSummary::BriefReport() const {
  char line[256];
  std::snprintf(line, sizeof(line), "%s: chi2 %.10g -> %.10g in %d iterations, %.3f s%s", engine.c_str(),
                initial_chi2, final_chi2, iterations, seconds, converged ? " (converged)" : "");
  return line;
}

const std::vector<EngineInfo>& Engines() {
  static const std::vector<EngineInfo> engines = {
      {"ceres",
       "Levenberg-Marquardt (Ceres, sparse Cholesky): the ground truth",
       {"--init", "--max-iterations", "--threads"}},
      {"sgd", "Olson's stochastic gradient descent (landmarks lumped into pose-pose constraints)",
       With(kIterativeOptions, {"--order", "--seed", "--state"}), true, true, true},
      {"gauss-seidel", "Gauss-Seidel relaxation of the linearised system", kIterativeOptions, true, false},
      {"mlr", "multi-level relaxation (Frese, Larsson, Duckett)", kIterativeOptions, true, false},
      {"treemap", "treemap (Frese 2006), fed the poses in id order as a robot would", kTreemapOptions, true,
       true, true, true},
      {"ekf",
       "extended Kalman filter over the current pose and every landmark (odometry only)",
       {"--polish"},
       false,
       true,
       true,
       true},
      {"cekf",
       "compressed EKF (Guivant & Nebot): the EKF with local-area updates and a compressed global update",
       {"--polish"},
       false,
       true,
       true,
       true},
      {"gn",
       "Gauss-Newton with a Levenberg-Marquardt fallback (analytic Jacobians, CHOLMOD Cholesky)",
       {"--init", "--max-iterations", "--function-tolerance", "--trace"}},
      {"auto",
       "the optimum: SGD passes until one lowers chi2 by < 5 % (at least 20, at most 300), then gn; "
       "from the chordal start too when chi2 fails the goodness-of-fit test",
       {"--init", "--max-iterations", "--function-tolerance", "--trace", "--sgd-iterations",
        "--sgd-min-iterations", "--sgd-decrease", "--fit-sigmas", "--order", "--seed"}},
      {"sgd-incremental",
       "Olson's online SGD (RSS 2007): poses fed in id order, per-pose information sizes each step, bounded "
       "work per step",
       {"--polish"},
       true,
       false,
       true,
       true},
  };
  return engines;
}

const EngineInfo* FindEngine(const std::string& name) {
  for (const EngineInfo& e : Engines())
    if (e.name == name) return &e;
  return nullptr;
}

std::string EngineNames() {
  std::string names;
  for (const EngineInfo& e : Engines()) names += (names.empty() ? "" : "|") + e.name;
  return names;
}

EngineSummary RunEngine(const std::string& name, const EngineOptions& options, Problem2D* problem) {
  const EngineInfo* info = FindEngine(name);
  if (!info) throw std::invalid_argument("unknown engine '" + name + "' (" + EngineNames() + ")");
  CheckTakes(*info, *problem);
  EngineSummary summary = Dispatch(name, options, problem);
  CheckFinite(summary, *problem);
  return summary;
}

json ToJson(const EngineSummary& s, bool with_trace) {
  json out = {{"engine", s.engine},
              {"initial_chi2", s.initial_chi2},
              {"final_chi2", s.final_chi2},
              {"iterations", s.iterations},
              {"seconds", s.seconds},
              {"converged", s.converged},
              {"stop_reason", s.stop_reason.empty() ? json(nullptr) : json(s.stop_reason)},
              {"summary", s.details},
              {"options", s.options}};
  if (with_trace && !s.step_trace.is_null()) {
    out["trace"] = s.step_trace;
  } else if (with_trace) {
    out["trace"] = s.trace;
  }
  return out;
}

}  // namespace loopbench
