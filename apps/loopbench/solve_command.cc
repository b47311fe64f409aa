// loopbench solve: optimise a graph with an engine of the registry (engine/registry.h) and write the report
// JSON (the same keys for every engine).

#include <algorithm>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.h"
#include "common.h"
#include "loopbench/engine/registry.h"
#include "loopbench/experiments/map_snapshot.h"
#include "loopbench/io/g2o.h"
#include "loopbench/model/quality.h"
#include "loopbench/plots/floor_plan.h"
#include "loopbench/plots/frames.h"
#include "loopbench/report/provenance.h"

namespace loopbench::cli {
namespace {

// Ceres from `init` ("best": every start), as the engine itself or as the polish after another engine.
GroundTruthOptions CeresOptions(const SolveCommandOptions& o, const std::string& init_name) {
  GroundTruthOptions options;
  if (init_name == "best") {
    options.initialisations = GroundTruthOptions::Best();
  } else {
    Initialisation init;
    if (!ParseInitialisation(init_name, &init))
      throw UsageError("unknown initialisation '" + init_name + "'");
    options.initialisations = {init};
  }
  if (o.max_iterations > 0) options.max_iterations = o.max_iterations;
  options.num_threads = o.threads;
  if (std::string why; !options.IsValid(&why)) throw UsageError(why);
  return options;
}

// The registry's options from the command line (only the chosen engine's part is read).
EngineOptions MakeEngineOptions(const SolveCommandOptions& o) {
  EngineOptions options;
  options.ceres = CeresOptions(o, o.engine == "ceres" ? o.init : "file");
  StoppingRule stopping;
  stopping.max_iterations = o.iterations;
  stopping.max_seconds = o.seconds;
  stopping.relative_decrease = o.relative_decrease;
  if (std::string why; !stopping.IsValid(&why)) throw UsageError(why);
  options.SetStopping(stopping);
  options.sgd.order = o.order == "shuffled" ? SgdOptions::Order::kShuffled : SgdOptions::Order::kFile;
  options.sgd.seed = o.seed;
  if (!ParseSgdState(o.state, &options.sgd.state)) throw UsageError("unknown sgd state '" + o.state + "'");
  TreemapSolveOptions& t = options.treemap;
  t.driver.window = o.window;
  t.driver.sparsify = o.sparsify;
  t.driver.filter_revisits = o.filter_revisits;
  t.driver.settle_steps = o.settle_steps;
  t.driver.backend.storage =
      o.storage == "float" ? TreemapOptions::Storage::kFloat : TreemapOptions::Storage::kDouble;
  t.final_relinearizations = o.relinearize;
  t.driver.relinearize_threshold = o.relinearize_threshold;
  t.driver.relinearize_error = o.relinearize_error;
  t.driver.relinearize_max_drift = o.relinearize_max_drift;
  t.driver.rotate_joined_threshold = o.rotate_joined;
  t.driver.rotate_max_leaves = o.rotate_max_leaves;
  t.driver.rotate_checks_per_step = o.rotate_checks;
  t.driver.relinearize_max_leaves = o.relinearize_max_leaves;
  t.driver.relinearize_rounds = o.relinearize_rounds;
  // Every pose keeps a live estimate unless asked: --out then writes the optimum of the final
  // linearisation and final_chi2 means what it says.
  t.marginalize =
      o.marginalize_poses ? TreemapSolveOptions::Marginalize::kAuto : TreemapSolveOptions::Marginalize::kNo;
  if (std::string why; !t.IsValid(&why)) throw UsageError(why);
  options.gn.max_iterations = o.max_iterations > 0 ? o.max_iterations : 2000;
  options.gn.function_tolerance = o.function_tolerance;
  AutoOptions& a = options.auto_sgd_gn;
  a.gn = options.gn;
  a.sgd.stopping.min_iterations = o.sgd_min_iterations;
  a.sgd.order = options.sgd.order;
  a.sgd.seed = o.seed;
  a.sgd.stopping.max_iterations = o.sgd_iterations;
  a.sgd.stopping.relative_decrease = o.sgd_decrease;
  a.fit_sigmas = o.fit_sigmas;
  if (std::string why; !a.IsValid(&why)) throw UsageError(why);
  return options;
}

FrameOptions MakeFrameOptions(const SolveCommandOptions& o) {
  FrameOptions frame_options;
  frame_options.dir = o.frames;
  frame_options.every = o.every;
  frame_options.text = ProvenanceText(CollectProvenance({o.in, std::nullopt, o.command_line}));
  frame_options.text["engine"] = o.engine;
  if (std::string why; !frame_options.IsValid(&why)) throw UsageError(why);
  return frame_options;
}

// With --frames: a writer of the growing map, hooked into the driver's steps (outside their timing).
std::unique_ptr<TreemapFrameWriter> TreemapFrames(const SolveCommandOptions& o, const Problem2D& problem,
                                                  TreemapSolveOptions* options) {
  FrameOptions frame_options = MakeFrameOptions(o);
  Problem2D truth;
  if (!o.frames_truth.empty()) {
    truth = ReadInput(o.frames_truth, o.format, {o.strict, o.quiet}, nullptr);
    frame_options.text["truth"] = o.frames_truth;
  }
  FloorPlan plan;
  if (!o.frames_plan.empty()) {
    plan = ReadFloorPlan(o.frames_plan);
    frame_options.text["plan"] = o.frames_plan;
  }
  auto frames =
      std::make_unique<TreemapFrameWriter>(frame_options, problem, o.frames_truth.empty() ? nullptr : &truth,
                                           o.frames_plan.empty() ? nullptr : &plan);
  options->step_observer = [writer = frames.get()](const Slam2DDriver& driver, const Slam2DStepRecord& r) {
    writer->Observe(driver, r);
  };
  return frames;
}

// Runs the engine; with --frames, draws the map as it goes (outside the engine's timing).
EngineSummary RunWithFrames(const SolveCommandOptions& o, const EngineOptions& base, Problem2D* problem,
                            nlohmann::json* frames_json) {
  if (o.frames.empty()) return RunEngine(o.engine, base, problem);
  EngineOptions options = base;
  if (o.engine == "treemap") {
    std::unique_ptr<TreemapFrameWriter> frames = TreemapFrames(o, *problem, &options.treemap);
    EngineSummary summary = RunEngine(o.engine, options, problem);
    *frames_json = {{"dir", o.frames},
                    {"every", o.every},
                    {"written", frames->frames()},
                    {"truth", o.frames_truth},
                    {"plan", o.frames_plan}};
    return summary;
  }
  if (!problem->points.empty())
    throw UsageError("--frames draws pose graphs only; " + o.in + " has landmarks");
  FrameWriter frames(MakeFrameOptions(o), FrameBounds(*problem));  // the start's bounds: no jumps
  StoppingRule stopping = options.sgd.stopping;
  stopping.observer = [&](const TracePoint& t) { frames.Observe(*problem, t); };
  options.SetStopping(stopping);
  EngineSummary summary = RunEngine(o.engine, options, problem);
  frames.Finish(*problem, summary.trace.back());
  *frames_json = {{"dir", o.frames}, {"every", o.every}, {"written", frames.frames()}};
  return summary;
}

// The problem as the engine may take it: usage errors for what it does not solve, and the start of --init.
void Prepare(const SolveCommandOptions& o, const EngineInfo& info, Problem2D* problem) {
  if (!info.landmarks && !problem->points.empty())
    throw UsageError("engine '" + o.engine + "' solves pose graphs only; " + o.in + " has landmarks");
  if (!info.pose_graphs && problem->points.empty())
    throw UsageError("engine '" + o.engine + "' solves landmark problems only; " + o.in + " has none");
  if (info.single_pose_gauge && (problem->GaugePoses().size() != 1 || !problem->fixed_points.empty()))
    throw UsageError("engine '" + o.engine + "' needs a gauge of one pose; " + o.in +
                     " fixes several vertices");
  if (o.engine == "ceres" || info.incremental) return;  // Ceres starts itself; incremental engines step
  Initialisation init;
  ParseInitialisation(o.init, &init);
  InitialiseStart(init, {}, problem);
}

// --quality: the optimum of the same data is Ceres to convergence from the engine's result and from the
// input's estimate, whichever ends lower; both maps are judged against it (model/quality.h).
nlohmann::json Quality(const SolveCommandOptions& o, const EngineOptions& options, const Problem2D& input,
                       const Problem2D& result) {
  EngineOptions ceres = options;
  ceres.ceres.initialisations = {Initialisation::kFile};
  ceres.ceres.max_iterations = std::max(o.max_iterations, 1000);
  Problem2D from_result = result, from_input = input;
  const EngineSummary a = RunEngine("ceres", ceres, &from_result);
  const EngineSummary b = RunEngine("ceres", ceres, &from_input);
  const bool result_lower = a.final_chi2 <= b.final_chi2;
  const Problem2D& optimum = result_lower ? from_result : from_input;
  const EngineSummary& best = result_lower ? a : b;
  Problem2D truth;
  if (!o.frames_truth.empty()) truth = ReadInput(o.frames_truth, o.format, {o.strict, o.quiet}, nullptr);
  const Problem2D* t = o.frames_truth.empty() ? nullptr : &truth;
  nlohmann::json q;
  q["optimum"] = {{"chi2_star", best.final_chi2},
                  {"from", result_lower ? "the engine's result" : "the input's estimate"},
                  {"iterations", best.iterations},
                  {"converged", best.converged},
                  {"other_start_chi2", result_lower ? b.final_chi2 : a.final_chi2}};
  q["engine"] = ToJson(CompareToOptimum(result, optimum, t));
  q["input_estimate"] = ToJson(CompareToOptimum(input, optimum, t));
  q["truth"] = o.frames_truth.empty() ? nlohmann::json(nullptr) : nlohmann::json(o.frames_truth);
  return q;
}

}  // namespace

int RunSolve(const SolveCommandOptions& o) {
  const EngineInfo* info = FindEngine(o.engine);
  if (!info) throw UsageError("unknown engine '" + o.engine + "' (" + EngineNames() + ")");
  if (o.engine != "ceres" && o.init == "best") throw UsageError("--init best is for --engine ceres");
  const EngineOptions options = MakeEngineOptions(o);

  ReadSummary read;
  FileFormat format;
  Problem2D problem = ReadInput(o.in, o.format, {o.strict, o.quiet}, &read, &format);
  if (!o.out.empty()) {  // fail now, not after the solve, if the result cannot be written as g2o
    std::ostringstream probe;
    WriteG2o(problem, probe);
  }
  Progress("loopbench solve: " + o.in + ": " + std::to_string(problem.num_vertices()) + " vertices, " +
           std::to_string(problem.num_edges()) + " edges; " + o.engine + " from " + o.init);
  const Problem2D input = o.quality ? problem : Problem2D{};  // the file's estimate, for --quality
  Prepare(o, *info, &problem);

  nlohmann::json frames;
  const EngineSummary summary = RunWithFrames(o, options, &problem, &frames);
  Progress(summary.BriefReport());
  nlohmann::json report = ToJson(summary, !o.trace.empty());
  if (!o.trace.empty()) {
    WriteText(o.trace, report["trace"].dump(1) + "\n");
    report.erase("trace");
  }
  report["init"] = info->incremental ? "incremental" : o.init;
  report["best_init"] = o.engine == "ceres" ? summary.details["best_init"] : nlohmann::json(nullptr);
  if (!frames.is_null()) report["options"]["frames"] = frames;
  if (o.polish) {
    const EngineSummary polish = RunEngine("ceres", options, &problem);
    Progress("polish: " + polish.BriefReport());
    report["polish"] = ToJson(polish);
    report["final_chi2"] = polish.final_chi2;
    report["seconds"] = summary.seconds + polish.seconds;
    report["converged"] = polish.converged;
    report["engine_final_chi2"] = summary.final_chi2;
  }
  if (o.quality) report["quality"] = Quality(o, options, input, problem);
  report["vertices"] = problem.num_vertices();
  report["edges"] = problem.num_edges();
  report["poses"] = problem.poses.size();
  report["points"] = problem.points.size();
  report["input_format"] = std::string(ToString(format));
  report["unknown_records"] = read.unknown_records;
  report["provenance"] = CollectProvenance({o.in, std::nullopt, o.command_line});

  if (!o.out.empty()) WriteG2oFile(problem, o.out);
  WriteText(o.report, report.dump(2) + "\n");
  return 0;
}

}  // namespace loopbench::cli
