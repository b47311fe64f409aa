#include "olson2006.h"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "levels.h"
#include "loopbench/ceres/ground_truth.h"
#include "loopbench/engine/registry.h"
#include "loopbench/experiments/run_support.h"
#include "loopbench/io/format.h"
#include "loopbench/model/chi2.h"
#include "loopbench/model/input_error.h"
#include "loopbench/model/invalid.h"
#include "loopbench/model/quality.h"
#include "loopbench/plots/frames.h"
#include "loopbench/relax/gauss_seidel.h"
#include "loopbench/relax/mlr.h"
#include "loopbench/report/json_fields.h"
#include "loopbench/report/provenance.h"
#include "loopbench/sgd/olson.h"
#include "loopbench/sim/manhattan.h"
#include "quality.h"
#include "scale.h"

namespace loopbench::olson2006 {
namespace {

using nlohmann::json;

struct Input {
  std::string name;
  Problem2D problem;       // dead-reckoning (or file) estimate
  std::vector<SE2> truth;  // empty when unknown
  std::optional<std::uint64_t> seed;
  std::string path;  // empty when generated
};

// The next 1, 2 or 5 times a power of ten seconds after `t`.
double NextRoundSeconds(double t) {
  for (int exponent = -3;; ++exponent)
    for (double mantissa : {1.0, 2.0, 5.0})
      if (const double budget = mantissa * std::pow(10.0, exponent); budget > t) return budget;
}

// The trace thinned to about 20 points per decade of iterations (and the last), so that a 20 s run of
// Gauss-Seidel (tens of thousands of sweeps) stays a small file; also kept: the first row at or past each
// round time (1, 2, 5 x 10^k s), the state a run with that time budget would stop in (the figures' panels
// at equal time budgets). Times to levels use the full trace.
json ThinTrace(const json& trace) {
  json thin = json::array();
  double next = 0.0, next_seconds = 1e-3;
  for (size_t i = 0; i < trace.size(); ++i) {
    const double seconds = trace[i]["seconds"].get<double>();
    if (static_cast<double>(i) >= next || seconds >= next_seconds || i + 1 == trace.size()) {
      thin.push_back(trace[i]);
      next = std::max(next + 1.0, std::floor(static_cast<double>(i) * 1.122));  // 10^(1/20)
      next_seconds = NextRoundSeconds(seconds);
    }
  }
  return thin;
}

// Ceres from every start (the best one wins), to convergence; its summary in *record and, with `check`,
// the optimum's estimate in *optimum and OptimumCheck's verdict in *check.
double ChiStar(const Problem2D& problem, json* record, Problem2D* optimum = nullptr, json* check = nullptr) {
  Problem2D copy = problem;
  GroundTruthOptions gt;
  gt.initialisations = GroundTruthOptions::Best();
  gt.max_iterations = 1000;
  const GroundTruthSummary s = SolveGroundTruth(gt, &copy);
  *record = ToJson(s);
  if (check) *check = OptimumCheck(s, copy, gt.max_iterations);
  if (optimum) *optimum = std::move(copy);
  return s.best().final_chi2;
}

// Ceres (Levenberg-Marquardt) from the problem's current estimate, up to ceres_max_iterations.
json Polish(Problem2D* p, const Options& o) {
  GroundTruthOptions from_estimate;
  from_estimate.max_iterations = o.ceres_max_iterations;
  const GroundTruthSummary s = SolveGroundTruth(from_estimate, p);
  return {{"final_chi2", s.best().final_chi2},
          {"iterations", s.best().iterations},
          {"converged", s.best().converged},
          {"seconds", s.seconds}};
}

// One engine from the input's estimate under the shared time budget and its own iteration cap; `p` ends at
// its final map and `snapshots` hold its maps at the panels' budgets.
json RunOne(const std::string& name, int cap, const Input& in, const Options& o, double chi2_star,
            Problem2D* p, BudgetSnapshots* snapshots) {
  EngineOptions options;
  StoppingRule rule;
  rule.max_seconds = o.seconds_per_engine;
  rule.max_iterations = cap;
  std::optional<FrameWriter> frames;
  Problem2D truth;
  if (name == "sgd" && !o.frames_dir.empty() && !in.truth.empty()) {  // the generated world
    truth = in.problem;
    for (size_t i = 0; i < truth.poses.size(); ++i) truth.poses[i].estimate = in.truth[i];
    FrameOptions f;
    f.dir = o.frames_dir;
    f.every = o.frames_every;
    f.text = ProvenanceText(CollectProvenance({in.path, in.seed, o.command_line}));
    f.text["engine"] = "sgd";
    f.text["Caption"] = "SGD on " + in.name + " (ground truth in light green)";
    frames.emplace(f, FrameBounds(*p, &truth), &truth);
  }
  rule.observer = [&](const TracePoint& t) {
    snapshots->Observe(t);
    if (frames) frames->Observe(*p, t);
  };
  options.SetStopping(rule);
  const EngineSummary s = RunEngine(name, options, p);
  snapshots->Finish(s.trace.back());
  if (frames) frames->Finish(*p, s.trace.back());
  json e = ToJson(s, true);
  e["trace"] = ThinTrace(e["trace"]);
  e["trace_thinned"] = "about 20 points per decade of iterations, and the last";
  e["time_to_level"] = TimesToLevels(s.trace, chi2_star);
  if (frames) e["frames"] = {{"dir", o.frames_dir}, {"every", o.frames_every}, {"written", frames->frames()}};
  return e;
}

json Compare(const Input& in, const Options& o) {
  json result;
  result["input"] = in.name;
  json ceres, quality;
  Problem2D optimum;
  const double chi2_star = ChiStar(in.problem, &ceres, &optimum, &quality["optimum"]);
  result["chi2_star"] = chi2_star;
  result["ceres"] = ceres;
  result["initial_chi2"] = Chi2(in.problem);
  Problem2D truth = in.problem;
  for (size_t i = 0; i < in.truth.size(); ++i) truth.poses[i].estimate = in.truth[i];
  const Problem2D* t = in.truth.empty() ? nullptr : &truth;
  const std::vector<double> budgets = EqualTimeBudgets(o.seconds_per_engine);
  quality["note"] =
      "each map against the optimum (Ceres from every start, to convergence): Delta chi2 = chi2 - chi2*, "
      "dof = 3 per pose less the gauge pose's 3, position RMS after a rigid alignment to the optimum and to "
      "the truth (null without one); engines at the map panels' budgets, the state a run with that budget "
      "stops in (the first trace row at or past it; the final map when the run stopped earlier)";
  quality["optimum"]["rms_to_truth_m"] = ToJson(CompareToOptimum(optimum, optimum, t))["rms_to_truth_m"];
  quality["budgets_seconds"] = budgets;
  quality["dead_reckoning"] = ToJson(CompareToOptimum(in.problem, optimum, t));

  // The three engines through the registry, each with its own iteration cap under the shared time budget.
  const std::map<std::string, int> max_iterations = {
      {"gauss-seidel", o.max_gauss_seidel_sweeps}, {"mlr", o.max_mlr_cycles}, {"sgd", o.max_sgd_iterations}};
  json engines = json::object();
  for (const auto& [name, cap] : max_iterations) {
    Problem2D p = in.problem;
    BudgetSnapshots snapshots(budgets, &p);
    json e = RunOne(name, cap, in, o, chi2_star, &p, &snapshots);
    for (const BudgetSnapshots::Snapshot& s : snapshots.snapshots())
      quality["engines"][name].push_back(SnapshotQuality(s, optimum, t));
    if (t) e["rms_position_error_m"] = quality["engines"][name].back()["rms_to_truth_m"];  // the final map
    if (name == "sgd") {  // SGD's result, polished
      e["then_ceres"] = Polish(&p, o);
      quality["sgd_then_ceres"] = ToJson(CompareToOptimum(p, optimum, t));
    }
    engines[name] = e;
  }
  result["engines"] = engines;
  Problem2D from_start = in.problem;
  result["ceres_from_start"] = Polish(&from_start, o);
  quality["ceres_from_start"] = ToJson(CompareToOptimum(from_start, optimum, t));
  if (t) {
    result["chi2_ground_truth"] = Chi2(truth);
    result["rms_position_error_dead_reckoning_m"] = quality["dead_reckoning"]["rms_to_truth_m"];
  }
  result["quality"] = quality;
  result["provenance"] = CollectProvenance({in.path, in.seed, o.command_line});
  return result;
}

json PoorInitial(const Input& in, const Options& o) {
  json r;
  r["input"] = in.name;
  json ceres_record;
  r["chi2_star"] = ChiStar(in.problem, &ceres_record);
  r["initial_chi2"] = Chi2(in.problem);
  GroundTruthOptions from_file;
  from_file.max_iterations = o.ceres_max_iterations;
  {
    Problem2D p = in.problem;
    const GroundTruthSummary s = SolveGroundTruth(from_file, &p);
    r["ceres_from_dead_reckoning"] = {{"final_chi2", s.best().final_chi2},
                                      {"iterations", s.best().iterations},
                                      {"converged", s.best().converged},
                                      {"seconds", s.seconds}};
  }
  Problem2D p = in.problem;
  SgdOptions sgd;
  sgd.stopping.max_iterations = o.poor_sgd_iterations;
  const IterativeSummary s = SolveSgd(sgd, &p);
  r["sgd"] = {{"final_chi2", s.final_chi2}, {"iterations", s.iterations}, {"seconds", s.seconds}};
  const GroundTruthSummary polish = SolveGroundTruth(from_file, &p);
  r["sgd_then_ceres"] = {{"final_chi2", polish.best().final_chi2},
                         {"iterations", polish.best().iterations},
                         {"converged", polish.best().converged},
                         {"seconds", s.seconds + polish.seconds}};
  return r;
}

Input Generated(const Options& o, double rotation_noise) {
  ManhattanOptions m;
  m.poses = o.poses;
  m.seed = o.seed;
  m.extra_rotation_sigma = rotation_noise;
  ManhattanWorld world = GenerateManhattan(m);
  std::ostringstream name;
  name << "manhattan" << o.poses << "_seed" << o.seed;
  if (rotation_noise > 0) name << "_rot" << rotation_noise;
  return {name.str(), std::move(world.problem), std::move(world.true_poses), o.seed, ""};
}

Input FromFile(const std::string& path) {
  return {std::filesystem::path(path).stem().string(),
          ReadProblemFile(path, DetectFileFormat(path)),
          {},
          std::nullopt,
          path};
}

bool HasPart(const Options& o, const std::string& part) {
  return std::find(o.parts.begin(), o.parts.end(), part) != o.parts.end();
}

}  // namespace

bool Options::IsValid(std::string* error) const {
  if (poses < 2 || poses > 10000000) return Invalid(error, "poses must be in [2, 10^7]");
  for (double sigma : rotation_noise) {
    if (!(sigma >= 0.0)) return Invalid(error, "rotation noise must be non-negative");
  }
  if (scale_poses != 0 && (scale_poses < 2 || scale_poses > 10000000))
    return Invalid(error, "scale_poses must be 0 or in [2, 10^7]");
  if (scale_iterations < 1) return Invalid(error, "scale_iterations must be positive");
  if (!(seconds_per_engine > 0)) return Invalid(error, "seconds_per_engine must be positive");
  if (poor_sgd_iterations < 0 || ceres_max_iterations < 1)
    return Invalid(error, "iteration counts must be positive");
  if (out_dir.empty()) return Invalid(error, "out_dir must be given");
  if (frames_every < 1) return Invalid(error, "frames_every must be at least 1");
  if (!(state_space_seconds > 0) || state_space_max_iterations < 1 || state_space_scaling_iterations < 1)
    return Invalid(error, "state-space budgets must be positive");
  for (int n : state_space_sizes)
    if (n < 2 || n > 10000000) return Invalid(error, "state-space sizes must be in [2, 10^7]");
  if (!generated && tag.empty()) return Invalid(error, "a run without the generated world needs a tag");
  if (parts.empty()) return Invalid(error, "parts must name at least one of compare, poor, scale");
  for (const std::string& part : parts)
    if (part != "compare" && part != "poor" && part != "scale")
      return Invalid(error, "parts are compare, poor, scale");
  if (parts == std::vector<std::string>{"scale"} && scale_poses == 0)
    return Invalid(error, "--parts scale needs --scale-poses");
  return true;
}

LOOPBENCH_JSON_FIELDS(Options, poses, seed, files, seconds_per_engine, max_gauss_seidel_sweeps,
                      max_mlr_cycles, max_sgd_iterations, rotation_noise, poor_files, poor_sgd_iterations,
                      ceres_max_iterations, scale_poses, scale_iterations, parts, out_dir, frames_dir,
                      frames_every, generated, tag, state_space, state_space_seconds,
                      state_space_max_iterations, state_space_sizes, state_space_scaling_iterations)

json ToJson(const Options& o) { return o; }

namespace {

// Part (1): every engine from dead reckoning on the generated world and the files.
void ComparePart(const Options& o, const std::filesystem::path& dir, std::ostringstream& md) {
  md << "| input | chi2* | engine | time to 10x | time to 2x | time to 1.1x | final chi2 (iterations, s) |\n"
     << "|---|---|---|---|---|---|---|\n";
  std::vector<Input> inputs;
  if (o.generated) inputs.push_back(Generated(o, 0.0));
  for (const std::string& f : o.files) inputs.push_back(FromFile(f));
  std::ostringstream ratios;
  ratios.precision(3);
  ratios << "\n| input | level | GS / SGD | MLR / SGD |\n|---|---|---|---|\n";
  std::string quality = "\n" + QualityTableHeader();
  for (const Input& in : inputs) {
    json r = Compare(in, o);
    r["options"] = ToJson(o);
    // Time ratios at the same chi2 level; "not reached" when an engine never got there within its budget.
    json ratio_json = json::object();
    for (const char* level : {"10x", "2x", "1.1x"}) {
      const json& sgd = r["engines"]["sgd"]["time_to_level"][level];
      ratios << "| " << in.name << " | " << level << " | ";
      for (const char* engine : {"gauss-seidel", "mlr"}) {
        const json& other = r["engines"][engine]["time_to_level"][level];
        json value = nullptr;
        if (!sgd.is_null() && sgd["seconds"].get<double>() == 0.0) {
          ratios << "SGD at start";  // the start is already at this level
        } else if (!sgd.is_null() && !other.is_null()) {
          value = other["seconds"].get<double>() / sgd["seconds"].get<double>();
          ratios << value.get<double>();
        } else {
          ratios << (sgd.is_null() ? "SGD not reached" : "not reached");
        }
        ratios << (engine[0] == 'g' ? " | " : " |\n");
        ratio_json[engine][level] = value;
      }
    }
    r["time_ratio_to_sgd"] = ratio_json;
    quality += QualityTableRows(in.name, r["quality"]);
    experiments::WriteJson(dir / ("comparison_" + in.name + ".json"), r);
    for (const char* engine : {"gauss-seidel", "mlr", "sgd"}) {
      const json& e = r["engines"][engine];
      md << "| " << in.name << " | " << r["chi2_star"].get<double>() << " | " << engine << " | "
         << LevelCells(e["time_to_level"]) << " | " << e["final_chi2"].get<double>() << " ("
         << e["iterations"].get<int>() << ", " << e["seconds"].get<double>() << ") |\n";
    }
    for (const auto& [label, j] : {std::pair{"sgd then ceres", r["engines"]["sgd"]["then_ceres"]},
                                   std::pair{"ceres from the start", r["ceres_from_start"]}}) {
      md << "| " << in.name << " | " << r["chi2_star"].get<double>() << " | " << label << " | | | | "
         << j["final_chi2"].get<double>() << " (" << j["iterations"].get<int>() << " Ceres iterations, "
         << j["seconds"].get<double>() << " s) |\n";
    }
  }

  md << ratios.str() << quality;
}

// Part (2): poor initial estimates.
void PoorPart(const Options& o, const std::filesystem::path& dir, const std::string& suffix,
              std::ostringstream& md) {
  json poor = json::array();
  md << "\n| input | chi2* | Ceres from dead reckoning | SGD | SGD then Ceres |\n|---|---|---|---|---|\n";
  std::vector<Input> poor_inputs;
  if (o.generated)
    for (double sigma : o.rotation_noise) poor_inputs.push_back(Generated(o, sigma));
  for (const std::string& f : o.poor_files) poor_inputs.push_back(FromFile(f));
  for (const Input& in : poor_inputs) {
    json r = PoorInitial(in, o);
    md << "| " << in.name << " | " << r["chi2_star"].get<double>() << " | "
       << r["ceres_from_dead_reckoning"]["final_chi2"].get<double>() << " | "
       << r["sgd"]["final_chi2"].get<double>() << " | " << r["sgd_then_ceres"]["final_chi2"].get<double>()
       << " |\n";
    r["provenance"] = CollectProvenance({in.path, in.seed, o.command_line});
    poor.push_back(r);
  }
  // Each run's provenance names its input; the file's own block names the run as a whole.
  experiments::WriteJson(dir / ("poor_initial" + suffix + ".json"),
                         {{"runs", poor},
                          {"options", ToJson(o)},
                          {"provenance", CollectProvenance({"", o.seed, o.command_line})}});
}

}  // namespace

std::string Run(const Options& o) {
  const std::filesystem::path dir = experiments::OutputDirectory(o.out_dir);
  std::ostringstream md;
  md.precision(6);
  const std::string suffix = o.tag.empty() ? "" : "_" + o.tag;
  if (HasPart(o, "compare")) ComparePart(o, dir, md);
  if (HasPart(o, "poor")) PoorPart(o, dir, suffix, md);
  if (HasPart(o, "scale") && o.scale_poses > 0) ScalePart(o, dir, md);
  // The summary holds parts (1) and (2): a run of fewer parts leaves the full run's summary as it is.
  if (HasPart(o, "compare") && HasPart(o, "poor"))
    std::ofstream(dir / ("summary" + suffix + ".md")) << md.str();
  return md.str();
}

}  // namespace loopbench::olson2006
