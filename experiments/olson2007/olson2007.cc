#include "olson2007.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>

#include "loopbench/engine/registry.h"
#include "loopbench/experiments/run_support.h"
#include "loopbench/gn/gauss_newton.h"
#include "loopbench/io/format.h"
#include "loopbench/model/chi2.h"
#include "loopbench/model/initialise.h"
#include "loopbench/model/quality.h"
#include "loopbench/report/json_fields.h"
#include "loopbench/report/provenance.h"
#include "online.h"
#include "summary.h"

namespace loopbench::olson2007 {
namespace {

using nlohmann::json;

void SetEstimate(const std::vector<SE2>& x, Problem2D* p) {
  for (size_t r = 0; r < p->poses.size(); ++r) p->poses[r].estimate = x[r];
}

// gn to convergence from the incremental estimate and from the previous optimum continued by the
// incremental estimate's newer poses; the lower minimum.
std::vector<SE2> PrefixOptimum(Problem2D p, const std::vector<SE2>& start, const std::vector<SE2>& previous) {
  SetEstimate(start, &p);
  SolveGaussNewton({}, &p);
  std::vector<SE2> best(p.poses.size());
  for (size_t r = 0; r < best.size(); ++r) best[r] = p.poses[r].estimate;
  if (previous.empty()) return best;
  const double chi2_a = Chi2(p);
  std::vector<SE2> other = start;
  const size_t m = previous.size();
  const SE2 to_previous = previous[m - 1] * Inverse(start[m - 1]);
  for (size_t r = 0; r < other.size(); ++r) other[r] = r < m ? previous[r] : to_previous * start[r];
  SetEstimate(other, &p);
  SolveGaussNewton({}, &p);
  if (Chi2(p) < chi2_a)
    for (size_t r = 0; r < best.size(); ++r) best[r] = p.poses[r].estimate;
  return best;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n == 0 ? 0.0 : (n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]));
}

// chi2 / optimum; 1 when both are rounding noise (an odometry-only prefix: chi2* = 0 up to ~1e-27).
double Ratio(double chi2, double optimum) {
  constexpr double kNoise = 1e-12;
  if (optimum < kNoise) return chi2 < kNoise ? 1.0 : INFINITY;
  return chi2 / optimum;
}

// One method's runs: the checkpoints of the first, the step times of each.
struct MethodRuns {
  std::string name;
  std::vector<std::string> work;
  std::vector<Checkpoint> checkpoints;
  std::vector<double> mean, max, total;  // seconds, by run

  void Add(double mean_step, double max_step, double total_steps) {
    mean.push_back(mean_step), max.push_back(max_step), total.push_back(total_steps);
  }
  json Timing() const {
    return {{"mean_step_seconds", mean},
            {"max_step_seconds", max},
            {"total_step_seconds", total},
            {"median_mean_step_seconds", Median(mean)},
            {"median_max_step_seconds", Median(max)},
            {"median_total_step_seconds", Median(total)}};
  }
};

struct MethodSpec {
  std::string name;
  std::function<std::unique_ptr<OnlineMethod>()> make;
};

std::vector<MethodSpec> Methods(const Options& o) {
  std::vector<MethodSpec> m = {{"sgd-incremental", [&o] { return MakeSgdIncremental(o.sgd); }}};
  for (int k : o.batch_every)
    m.push_back({"gn every " + std::to_string(k), [k] { return MakeBatchEveryK(k); }});
  return m;
}

// max(1, timing_runs) runs of every online method through Feed, and timing_runs of treemap through the
// registry (the last entry), interleaved; checkpoints from the first run.
std::vector<MethodRuns> RunAll(const Options& o, const Problem2D& problem) {
  const std::vector<MethodSpec> specs = Methods(o);
  std::vector<MethodRuns> out(specs.size());
  for (int run = 0; run < std::max(1, o.timing_runs); ++run) {
    for (size_t m = 0; m < specs.size(); ++m) {
      const std::unique_ptr<OnlineMethod> method = specs[m].make();
      OnlineRun r = Feed(problem, run == 0 ? o.every : 0, method.get());
      out[m].Add(r.mean_step_seconds, r.max_step_seconds, r.total_step_seconds);
      if (run == 0) out[m].name = specs[m].name, out[m].work = method->WorkNames();
      if (run == 0) out[m].checkpoints = std::move(r.checkpoints);
      experiments::Progress("olson2007", "run " + std::to_string(run + 1) + ": " + specs[m].name);
    }
    if (o.timing_runs == 0) continue;
    if (out.size() == specs.size()) out.emplace_back().name = "treemap";
    EngineOptions options;
    Problem2D p = problem;
    const json d = RunEngine("treemap", options, &p).details;
    const double total = d.at("step_seconds").get<double>();
    out.back().Add(total / d.at("steps").get<double>(), d.at("slowest_step_seconds").get<double>(), total);
    experiments::Progress("olson2007", "run " + std::to_string(run + 1) + ": treemap");
  }
  return out;
}

// The estimate's excess over the prefix optimum (model/quality.h).
json Quality(const Problem2D& prefix, const std::vector<SE2>& estimate, const Problem2D& optimum) {
  Problem2D p = prefix;
  SetEstimate(estimate, &p);
  return ToJson(CompareToOptimum(p, optimum));
}

// The prefix optimum at each checkpoint of the first method (sgd-incremental), from its estimate and from
// the previous optimum; every method's chi2 there, its ratio to it and its quality (Quality), and dead
// reckoning's quality on the same prefix. Returns the optima.
json Evaluate(const Problem2D& problem, std::vector<MethodRuns>* methods, std::vector<json>* rows) {
  const std::vector<Checkpoint>& reference = methods->front().checkpoints;
  json optima = json::array();
  std::vector<SE2> previous;
  for (size_t c = 0; c < reference.size(); ++c) {
    Problem2D prefix = Prefix(problem, reference[c].poses);
    previous = PrefixOptimum(prefix, reference[c].estimate, previous);
    Problem2D optimum = prefix, dead_reckoning = prefix;
    SetEstimate(previous, &optimum);
    Initialise(Initialisation::kOdometry, &dead_reckoning);
    const double optimum_chi2 = Chi2(optimum);
    optima.push_back({{"poses", reference[c].poses},
                      {"edges", prefix.edges.size()},
                      {"optimum_chi2", optimum_chi2},
                      {"dead_reckoning", ToJson(CompareToOptimum(dead_reckoning, optimum))}});
    for (size_t m = 0; m < methods->size(); ++m) {
      if ((*methods)[m].checkpoints.empty()) continue;
      const Checkpoint& cp = (*methods)[m].checkpoints[c];
      json row = Quality(prefix, cp.estimate, optimum);
      row["poses"] = cp.poses;
      row["ratio"] = Ratio(row["chi2"].get<double>(), optimum_chi2);
      row["mean_step_seconds"] = cp.mean_step_seconds;
      row["max_step_seconds"] = cp.max_step_seconds;
      for (size_t i = 0; i < cp.max_work.size(); ++i)
        row["max_" + (*methods)[m].work[i] + "_in_a_step"] = cp.max_work[i];
      (*rows)[m].push_back(row);
    }
    experiments::Progress(
        "olson2007", std::to_string(reference[c].poses) + " poses: optimum " + std::to_string(optimum_chi2));
  }
  return optima;
}

// The largest, median and last of `key` over the rows.
json Spread(const json& rows, const char* key) {
  std::vector<double> v;
  for (const json& r : rows) v.push_back(r[key].get<double>());
  return {{"max", *std::max_element(v.begin(), v.end())}, {"median", Median(v)}, {"last", v.back()}};
}

json MethodJson(const MethodRuns& m, const json& rows) {
  json j = {{"name", m.name}, {"timing", m.Timing()}};
  if (rows.empty()) return j;
  std::vector<double> ratios;
  for (const json& r : rows) ratios.push_back(r["ratio"].get<double>());
  j["work"] = m.work;
  j["checkpoints"] = rows;
  j["max_ratio"] = *std::max_element(ratios.begin(), ratios.end());
  j["min_ratio"] = *std::min_element(ratios.begin(), ratios.end());
  j["median_ratio"] = Median(ratios);
  j["final_ratio"] = ratios.back();
  j["delta_chi2_per_dof"] = Spread(rows, "delta_chi2_per_dof");
  j["rms_to_optimum_m"] = Spread(rows, "rms_to_optimum_m");
  return j;
}

}  // namespace

Problem2D Prefix(const Problem2D& full, int n) {
  const std::vector<int> by_rank = full.PosesById();
  std::vector<int> rank(by_rank.size());
  for (size_t r = 0; r < by_rank.size(); ++r) rank[static_cast<size_t>(by_rank[r])] = static_cast<int>(r);
  Problem2D p;
  p.source = full.source + " (first " + std::to_string(n) + " poses)";
  for (int r = 0; r < n; ++r) p.poses.push_back(full.poses[static_cast<size_t>(by_rank[r])]);
  for (const PoseEdge& e : full.edges) {
    const int a = rank[static_cast<size_t>(e.from)], b = rank[static_cast<size_t>(e.to)];
    if (a >= n || b >= n) continue;
    PoseEdge f = e;
    f.from = a, f.to = b;
    p.edges.push_back(f);
  }
  p.fixed_poses = {0};
  p.ReindexVertices();
  return p;
}

bool Options::IsValid(std::string* error) const {
  if (every < 1) {
    if (error) *error = "--every must be >= 1";
    return false;
  }
  if (timing_runs < 0) {
    if (error) *error = "--timing-runs must be >= 0";
    return false;
  }
  for (int k : batch_every) {
    if (k < 1) {
      if (error) *error = "--batch-every: every k must be >= 1, got " + std::to_string(k);
      return false;
    }
  }
  return sgd.IsValid(error);
}

LOOPBENCH_JSON_FIELDS(Options, file, every, batch_every, timing_runs, out_dir)

json ToJson(const Options& o) {
  json j = o;
  j["sgd"] = loopbench::ToJson(o.sgd);
  return j;
}

std::string Run(const Options& o) {
  if (!std::filesystem::exists(o.file)) return "olson2007: skipped, " + o.file + " not found\n";
  const Problem2D problem = ReadProblemFile(o.file, DetectFileFormat(o.file));
  std::vector<MethodRuns> methods = RunAll(o, problem);
  std::vector<json> rows(methods.size(), json::array());
  const json optima = Evaluate(problem, &methods, &rows);
  json result = {{"input", std::filesystem::path(o.file).stem().string()}, {"prefix_optima", optima}};
  json dead_reckoning = json::array();
  for (const json& c : optima) dead_reckoning.push_back(c["dead_reckoning"]);
  result["dead_reckoning"] = {{"delta_chi2_per_dof", Spread(dead_reckoning, "delta_chi2_per_dof")},
                              {"rms_to_optimum_m", Spread(dead_reckoning, "rms_to_optimum_m")}};
  result["methods"] = json::array();
  for (size_t m = 0; m < methods.size(); ++m) result["methods"].push_back(MethodJson(methods[m], rows[m]));
  result["options"] = ToJson(o);
  result["provenance"] = CollectProvenance({o.file, std::nullopt, o.command_line});

  const std::string md = Summary(result);
  const std::filesystem::path dir = experiments::OutputDirectory(o.out_dir);
  experiments::WriteJson(dir / (result["input"].get<std::string>() + ".json"), result);
  std::ofstream(dir / "summary.md") << md;
  return md;
}

}  // namespace loopbench::olson2007
