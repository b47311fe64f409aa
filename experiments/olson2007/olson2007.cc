#include "olson2007.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>

#include "loopbench/engine/registry.h"
#include "loopbench/experiments/run_support.h"
#include "loopbench/gn/gauss_newton.h"
#include "loopbench/io/format.h"
#include "loopbench/model/chi2.h"
#include "loopbench/report/provenance.h"

namespace loopbench::olson2007 {
namespace {

using nlohmann::json;

// The incremental estimate at one checkpoint, and the work and step times since the previous one.
struct Checkpoint {
  int poses = 0;
  std::vector<SE2> estimate;  // by rank
  double mean_step_seconds = 0, max_step_seconds = 0;
  int max_updates = 0;
  long long max_increments = 0;
};

// The data so far: the poses of rank < n (renumbered by rank) and every edge between them.
Problem2D Prefix(const Problem2D& full, const std::vector<int>& by_rank, const std::vector<int>& rank,
                 int n) {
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

std::vector<Checkpoint> RunIncremental(const Options& o, const Problem2D& problem) {
  SgdIncremental sgd(o.sgd);
  ProblemStepSource steps(problem);
  std::vector<Checkpoint> out;
  Checkpoint cp;
  int k = 0, in_window = 0;
  double window_seconds = 0;
  for (Step step; steps.Next(&step); ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    sgd.Apply(step);
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    window_seconds += dt, ++in_window;
    cp.max_step_seconds = std::max(cp.max_step_seconds, dt);
    cp.max_updates = std::max(cp.max_updates, sgd.last_step_updates());
    cp.max_increments = std::max(cp.max_increments, sgd.last_step_increments());
    if ((k + 1) % o.every == 0 || k + 1 == steps.size()) {
      cp.poses = k + 1;
      cp.estimate = sgd.Poses();
      cp.mean_step_seconds = window_seconds / in_window;
      out.push_back(cp);
      cp = {};
      window_seconds = 0, in_window = 0;
    }
  }
  return out;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n == 0 ? 0.0 : (n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]));
}

// Mean step time of sgd-incremental and of treemap on the same file, runs interleaved.
json Timing(const Options& o, const Problem2D& problem) {
  std::vector<double> sgd, treemap;
  EngineOptions options;
  options.sgd_incremental = o.sgd;
  for (int run = 0; run < o.timing_runs; ++run) {
    Problem2D a = problem, b = problem;
    const EngineSummary s = RunEngine("sgd-incremental", options, &a);
    sgd.push_back(s.details.at("mean_step_seconds").get<double>());
    const EngineSummary t = RunEngine("treemap", options, &b);
    treemap.push_back(t.details.at("step_seconds").get<double>() / t.details.at("steps").get<double>());
    experiments::Progress("olson2007", "timing run " + std::to_string(run + 1));
  }
  return {{"runs", o.timing_runs},
          {"sgd_incremental_mean_step_seconds", sgd},
          {"treemap_mean_step_seconds", treemap},
          {"median_sgd_incremental", Median(sgd)},
          {"median_treemap", Median(treemap)},
          {"treemap_over_sgd_incremental", Median(treemap) / Median(sgd)}};
}

}  // namespace

bool Options::IsValid(std::string* error) const {
  if (every < 1) {
    if (error) *error = "--every must be >= 1";
    return false;
  }
  if (timing_runs < 0) {
    if (error) *error = "--timing-runs must be >= 0";
    return false;
  }
  return sgd.IsValid(error);
}

json ToJson(const Options& o) {
  return {{"file", o.file},
          {"every", o.every},
          {"sgd", loopbench::ToJson(o.sgd)},
          {"timing_runs", o.timing_runs},
          {"out_dir", o.out_dir}};
}

std::string Run(const Options& o) {
  if (!std::filesystem::exists(o.file)) return "olson2007: skipped, " + o.file + " not found\n";
  const Problem2D problem = ReadProblemFile(o.file, DetectFileFormat(o.file));
  const std::vector<int> by_rank = problem.PosesById();
  std::vector<int> rank(by_rank.size());
  for (size_t r = 0; r < by_rank.size(); ++r) rank[static_cast<size_t>(by_rank[r])] = static_cast<int>(r);

  const std::vector<Checkpoint> checkpoints = RunIncremental(o, problem);
  json rows = json::array();
  std::vector<double> ratios;
  std::vector<SE2> previous;
  double mean_step = 0;
  for (const Checkpoint& cp : checkpoints) {
    Problem2D prefix = Prefix(problem, by_rank, rank, cp.poses);
    SetEstimate(cp.estimate, &prefix);
    const double chi2 = Chi2(prefix);
    previous = PrefixOptimum(prefix, cp.estimate, previous);
    SetEstimate(previous, &prefix);
    const double optimum = Chi2(prefix);
    const double ratio = optimum > 0 ? chi2 / optimum : (chi2 == 0 ? 1.0 : INFINITY);
    ratios.push_back(ratio);
    mean_step += cp.mean_step_seconds * o.every;
    rows.push_back({{"poses", cp.poses},
                    {"edges", prefix.edges.size()},
                    {"chi2", chi2},
                    {"optimum_chi2", optimum},
                    {"ratio", ratio},
                    {"mean_step_seconds", cp.mean_step_seconds},
                    {"max_step_seconds", cp.max_step_seconds},
                    {"max_updates_in_a_step", cp.max_updates},
                    {"max_increments_in_a_step", cp.max_increments}});
    experiments::Progress("olson2007", std::to_string(cp.poses) + " poses: ratio " + std::to_string(ratio));
  }
  const std::string name = std::filesystem::path(o.file).stem().string();
  json result = {{"input", name},
                 {"checkpoints", rows},
                 {"max_ratio", *std::max_element(ratios.begin(), ratios.end())},
                 {"median_ratio", Median(ratios)},
                 {"final_ratio", ratios.back()}};
  if (o.timing_runs > 0) result["timing"] = Timing(o, problem);
  result["options"] = ToJson(o);
  result["provenance"] = CollectProvenance({o.file, std::nullopt, o.command_line});

  std::ostringstream md;
  md << std::setprecision(4) << "# olson2007 on " << name << "\n\n"
     << "chi2 of the incremental estimate / chi2 of the prefix optimum, at every " << o.every
     << "th pose: max " << result["max_ratio"].get<double>() << ", median "
     << result["median_ratio"].get<double>() << ", last " << ratios.back() << "\n";
  if (o.timing_runs > 0) {
    const json& t = result["timing"];
    md << "Mean step, median of " << o.timing_runs << " interleaved runs: sgd-incremental "
       << 1e6 * t["median_sgd_incremental"].get<double>() << " us, treemap "
       << 1e6 * t["median_treemap"].get<double>() << " us (treemap / sgd-incremental "
       << t["treemap_over_sgd_incremental"].get<double>() << ")\n";
  }
  md << "\n| poses | chi2 | prefix optimum | ratio | mean / max step (us) | max updates / increments in a "
        "step |\n"
     << "|---|---|---|---|---|---|\n";
  for (const json& r : rows) {
    md << "| " << r["poses"].get<int>() << " | " << r["chi2"].get<double>() << " | "
       << r["optimum_chi2"].get<double>() << " | " << r["ratio"].get<double>() << " | "
       << 1e6 * r["mean_step_seconds"].get<double>() << " / " << 1e6 * r["max_step_seconds"].get<double>()
       << " | " << r["max_updates_in_a_step"].get<int>() << " / "
       << r["max_increments_in_a_step"].get<long long>() << " |\n";
  }
  const std::filesystem::path dir(o.out_dir);
  std::filesystem::create_directories(dir);
  experiments::WriteJson(dir / (name + ".json"), result);
  std::ofstream(dir / "summary.md") << md.str();
  return md.str();
}

}  // namespace loopbench::olson2007
