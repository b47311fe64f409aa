#pragma once

// One interface over every engine: a name, the options it reads, and one summary type. `loopbench solve`
// and the experiments run engines through it, so every report has the same keys.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "loopbench/cekf/cekf_slam2d.h"
#include "loopbench/ceres/ground_truth.h"
#include "loopbench/ekf/ekf_slam2d.h"
#include "loopbench/gn/auto.h"
#include "loopbench/gn/gauss_newton.h"
#include "loopbench/model/iterative.h"
#include "loopbench/model/problem2d.h"
#include "loopbench/relax/gauss_seidel.h"
#include "loopbench/relax/mlr.h"
#include "loopbench/sgd/incremental.h"
#include "loopbench/sgd/olson.h"
#include "loopbench/treemap/solve.h"

namespace loopbench {

// Each engine reads its own member; SetStopping gives the iterative engines one stopping rule.
struct EngineOptions {
  GroundTruthOptions ceres;
  SgdOptions sgd;
  GaussSeidelOptions gauss_seidel;
  MlrOptions mlr;
  TreemapSolveOptions treemap;
  EkfOptions ekf;
  CekfOptions cekf;
  GaussNewtonOptions gn;
  AutoOptions auto_sgd_gn;  // --engine auto (its SGD budget is its own, not SetStopping's)
  SgdIncrementalOptions sgd_incremental;

  void SetStopping(const StoppingRule& rule);
};

// What every engine reports. `details` is the engine's own summary as JSON (its extra counters).
struct EngineSummary {
  std::string engine;
  int iterations = 0;  // iterations, sweeps or cycles; treemap and the EKF: steps
  double seconds = 0.0;
  double initial_chi2 = 0.0;  // at the estimate the engine started from
  double final_chi2 = 0.0;    // of the problem as the engine left it
  bool converged = false;
  std::string stop_reason;        // iterative engines; empty otherwise
  std::vector<TracePoint> trace;  // iterative engines: chi2 per iteration (of the lumped graph, see below)
  nlohmann::json step_trace;      // treemap: one row per step (TreemapSummary's trace)
  nlohmann::json details;         // the engine's Summary
  nlohmann::json options;         // the options it ran with

  std::string BriefReport() const;
};

struct EngineInfo {
  std::string name;
  std::string description;
  // Command-line options of `loopbench solve` this engine reads, besides --in/--out/--report/--format.
  std::vector<std::string> options;
  bool pose_graphs = true;         // solves pose graphs (with loop closures)
  bool landmarks = true;           // solves problems with point landmarks
  bool single_pose_gauge = false;  // needs exactly one fixed pose (no fixed points)
  bool incremental = false;        // fed the problem step by step in pose id order (model/step.h)
};

// Every engine, in a fixed order: ceres, sgd, gauss-seidel, mlr, treemap, ekf, cekf, gn, auto,
// sgd-incremental.
const std::vector<EngineInfo>& Engines();
// nullptr when no engine has this name.
const EngineInfo* FindEngine(const std::string& name);
// "ceres|sgd|..." for help texts.
std::string EngineNames();

// Runs the named engine on the problem's current estimate and leaves its result there. Throws
// std::invalid_argument for an unknown name, invalid options, or a problem the engine does not take (see
// EngineInfo), InputError where the input itself is at fault, including a non-finite chi2 or estimate
// after the engine (magnitudes it cannot compute in double precision).
//   sgd on a landmark problem optimises the poses of the lumped pose graph (sgd/lumped.h), then
//   recomputes the points; its chi2 values are of the landmark problem, its trace of the lumped graph.
//   ekf: a landmark problem whose pose edges are the odometry chain; each pose keeps the filtered estimate
//   it had after its own step, the landmarks their final one. cekf: the same, with the compressed EKF.
EngineSummary RunEngine(const std::string& name, const EngineOptions& options, Problem2D* problem);

// The common keys, "summary" (details), "options"; "trace" (trace or step_trace) only when `with_trace`.
nlohmann::json ToJson(const EngineSummary& summary, bool with_trace = false);

}  // namespace loopbench
