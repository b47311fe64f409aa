// loopbench solve: optimise a graph with an engine and write the report JSON (same keys for every engine).

#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.h"
#include "common.h"
#include "loopbench/ceres/ground_truth.h"
#include "loopbench/experiments/map_snapshot.h"
#include "loopbench/io/g2o.h"
#include "loopbench/model/chi2.h"
#include "loopbench/plots/floor_plan.h"
#include "loopbench/plots/frames.h"
#include "loopbench/relax/gauss_seidel.h"
#include "loopbench/relax/mlr.h"
#include "loopbench/report/provenance.h"
#include "loopbench/sgd/lumped.h"
#include "loopbench/sgd/olson.h"
#include "loopbench/treemap/solve.h"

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
  options.max_iterations = o.max_iterations;
  options.num_threads = o.threads;
  if (std::string why; !options.IsValid(&why)) throw UsageError(why);
  return options;
}

IterativeSummary RunEngine(const SolveCommandOptions& o, const StoppingRule& stopping, Problem2D* problem,
                           nlohmann::json* options_json);

// Runs the iterative engine named in `o` on the problem's current estimate (with --frames, drawing it).
IterativeSummary RunIterative(const SolveCommandOptions& o, Problem2D* problem,
                              nlohmann::json* options_json) {
  StoppingRule stopping;
  stopping.max_iterations = o.iterations;
  stopping.max_seconds = o.seconds;
  stopping.relative_decrease = o.relative_decrease;
  if (std::string why; !stopping.IsValid(&why)) throw UsageError(why);
  if (o.frames.empty()) return RunEngine(o, stopping, problem, options_json);
  FrameOptions frame_options;
  frame_options.dir = o.frames;
  frame_options.every = o.every;
  frame_options.text = ProvenanceText(CollectProvenance({o.in, std::nullopt, o.command_line}));
  frame_options.text["engine"] = o.engine;
  if (std::string why; !frame_options.IsValid(&why)) throw UsageError(why);
  FrameWriter frames(frame_options, FrameBounds(*problem));  // the start's bounds: the frames do not jump
  stopping.observer = [&](const TracePoint& t) { frames.Observe(*problem, t); };
  IterativeSummary summary = RunEngine(o, stopping, problem, options_json);
  frames.Finish(*problem, summary.trace.back());
  (*options_json)["frames"] = {{"dir", o.frames}, {"every", o.every}, {"written", frames.frames()}};
  Progress("loopbench solve: wrote " + std::to_string(frames.frames()) + " frames into " + o.frames);
  return summary;
}

IterativeSummary RunEngine(const SolveCommandOptions& o, const StoppingRule& stopping, Problem2D* problem,
                           nlohmann::json* options_json) {
  if (o.engine == "sgd") {
    if (problem->GaugePoses().size() > 1 || !problem->fixed_points.empty()) {
      throw UsageError("engine 'sgd' needs a gauge of one pose; " + o.in + " fixes several vertices");
    }
    SgdOptions options;
    options.stopping = stopping;
    options.order = o.order == "shuffled" ? SgdOptions::Order::kShuffled : SgdOptions::Order::kFile;
    options.seed = o.seed;
    *options_json = {{"stopping", ToJson(stopping)}, {"order", o.order}, {"seed", o.seed}};
    return SolveSgd(options, problem);
  }
  if (o.engine == "gauss-seidel") {
    GaussSeidelOptions options;
    options.stopping = stopping;
    *options_json = {{"stopping", ToJson(stopping)}};
    return SolveGaussSeidel(options, problem);
  }
  MlrOptions options;
  options.stopping = stopping;
  *options_json = {{"stopping", ToJson(stopping)},
                   {"pre_smoothing_sweeps", options.pre_smoothing_sweeps},
                   {"post_smoothing_sweeps", options.post_smoothing_sweeps},
                   {"coarsest_size", options.coarsest_size}};
  return SolveMlr(options, problem);
}

// With --frames: a writer of the growing map, hooked into the driver's steps (outside their timing).
std::unique_ptr<TreemapFrameWriter> TreemapFrames(const SolveCommandOptions& o, const Problem2D& problem,
                                                  TreemapSolveOptions* options) {
  FrameOptions frame_options;
  frame_options.dir = o.frames;
  frame_options.every = o.every;
  frame_options.text = ProvenanceText(CollectProvenance({o.in, std::nullopt, o.command_line}));
  frame_options.text["engine"] = o.engine;
  if (std::string why; !frame_options.IsValid(&why)) throw UsageError(why);
  Problem2D truth;
  if (!o.frames_truth.empty()) {
    truth = ReadInput(o.frames_truth, o.format, o.strict, nullptr);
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

// Treemap (treemap/solve.h): the problem fed step by step in pose id order, each new pose linearised from an
// earlier one, so --init does not apply; "iterations" are the steps.
void RunTreemap(const SolveCommandOptions& o, Problem2D* problem, nlohmann::json* report) {
  if (problem->GaugePoses().size() != 1 || !problem->fixed_points.empty()) {
    throw UsageError("engine 'treemap' needs a gauge of one pose; " + o.in + " fixes several vertices");
  }
  TreemapSolveOptions options;
  options.driver.window = o.window;
  options.driver.sparsify = o.sparsify;
  options.final_relinearizations = o.relinearize;
  // Every pose keeps a live estimate unless asked: --out then writes the optimum of the final
  // linearisation and final_chi2 means what it says.
  options.marginalize = o.marginalize_poses ? TreemapSolveOptions::Marginalize::kAuto
                                            : TreemapSolveOptions::Marginalize::kNo;
  if (std::string why; !options.IsValid(&why)) throw UsageError(why);
  std::unique_ptr<TreemapFrameWriter> frames;
  if (!o.frames.empty()) frames = TreemapFrames(o, *problem, &options);
  const TreemapSummary summary = SolveTreemap(options, problem);
  Progress(summary.BriefReport());
  nlohmann::json& r = *report;
  r["init"] = "incremental";
  r["best_init"] = nullptr;
  r["initial_chi2"] = summary.initial_chi2;
  r["final_chi2"] = summary.final_chi2;
  r["iterations"] = summary.steps;
  r["seconds"] = summary.seconds;
  r["converged"] = summary.converged;
  r["stop_reason"] = nullptr;
  r["options"] = ToJson(options);
  if (frames) {
    r["options"]["frames"] = {{"dir", o.frames},
                              {"every", o.every},
                              {"written", frames->frames()},
                              {"truth", o.frames_truth},
                              {"plan", o.frames_plan}};
    Progress("loopbench solve: wrote " + std::to_string(frames->frames()) + " frames into " + o.frames);
  }
  nlohmann::json summary_json = ToJson(summary);
  if (!o.trace.empty()) WriteText(o.trace, summary_json["trace"].dump(1) + "\n");
  summary_json.erase("trace");
  r["summary"] = summary_json;
}

}  // namespace

int RunSolve(const SolveCommandOptions& o) {
  const bool ceres = o.engine == "ceres";
  if (!ceres && o.init == "best") throw UsageError("--init best is for --engine ceres");
  const GroundTruthOptions ceres_options = CeresOptions(o, ceres ? o.init : "file");

  ReadSummary read;
  FileFormat format;
  Problem2D problem = ReadInput(o.in, o.format, o.strict, &read, &format);
  if (!o.out.empty()) {  // fail now, not after the solve, if the result cannot be written as g2o
    std::ostringstream probe;
    WriteG2o(problem, probe);
  }
  Progress("loopbench solve: " + o.in + ": " + std::to_string(problem.num_vertices()) + " vertices, " +
           std::to_string(problem.num_edges()) + " edges; " + o.engine + " from " + o.init);

  nlohmann::json report;
  report["engine"] = o.engine;
  report["init"] = o.init;
  if (ceres) {
    const GroundTruthSummary summary = SolveGroundTruth(ceres_options, &problem);
    Progress(summary.BriefReport());
    const GroundTruthRun& best = summary.best();
    report["best_init"] = std::string(ToString(best.initialisation));
    report["initial_chi2"] = best.initial_chi2;
    report["final_chi2"] = best.final_chi2;
    report["iterations"] = best.iterations;
    report["seconds"] = summary.seconds;
    report["converged"] = best.converged;
    report["stop_reason"] = nullptr;
    report["summary"] = ToJson(summary);
    report["options"] = ToJson(ceres_options);
  } else if (o.engine == "treemap") {
    RunTreemap(o, &problem, &report);
  } else {
    Initialisation init;
    ParseInitialisation(o.init, &init);
    Initialise(init, &problem);
    nlohmann::json options_json;
    IterativeSummary summary;
    if (problem.points.empty()) {
      summary = RunIterative(o, &problem, &options_json);
    } else {
      // Landmarks: lump them into pose-pose constraints, optimise the poses, recompute the points, and report
      // the chi2 of the original landmark problem (the engine's own trace is of the lumped graph).
      if (o.engine != "sgd") {
        throw UsageError("engine '" + o.engine + "' solves pose graphs only; " + o.in + " has landmarks");
      }
      const double initial_chi2 = Chi2(problem);
      LumpedGraph lumped = LumpLandmarks(problem);
      summary = RunIterative(o, &lumped.pose_graph, &options_json);
      for (size_t i = 0; i < problem.poses.size(); ++i)
        problem.poses[i].estimate = lumped.pose_graph.poses[i].estimate;
      RecomputePoints(&problem);
      report["lumped"] = {
          {"lumped_edges", lumped.lumped_edges},
          {"skipped_pairs", lumped.skipped_pairs},
          {"initial_chi2", summary.initial_chi2},
          {"final_chi2", summary.final_chi2},
          {"rule",
           "each observer linked to the previous observer of the landmark; pairs sharing >= 2 landmarks"}};
      summary.initial_chi2 = initial_chi2;
      summary.final_chi2 = Chi2(problem);
    }
    Progress(summary.BriefReport());
    report["best_init"] = nullptr;
    report["initial_chi2"] = summary.initial_chi2;
    report["final_chi2"] = summary.final_chi2;
    report["iterations"] = summary.iterations;
    report["seconds"] = summary.seconds;
    report["converged"] = summary.converged;
    report["stop_reason"] = summary.stop_reason;
    report["options"] = options_json;
    nlohmann::json summary_json = ToJson(summary);
    if (!o.trace.empty()) WriteText(o.trace, summary_json["trace"].dump(1) + "\n");
    summary_json.erase("trace");
    report["summary"] = summary_json;
    report["trace_chi2_of"] = problem.points.empty() ? "the problem" : "the lumped pose graph";
    if (o.polish) {
      const GroundTruthSummary polish = SolveGroundTruth(ceres_options, &problem);
      Progress("polish: " + polish.BriefReport());
      report["polish"] = ToJson(polish);
      report["final_chi2"] = polish.best().final_chi2;
      report["seconds"] = summary.seconds + polish.seconds;
      report["converged"] = polish.best().converged;
      report["engine_final_chi2"] = summary.final_chi2;
    }
  }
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
