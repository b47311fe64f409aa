// olson2006 --state-space: the talk's "importance of state space" slide, measured. SGD on the incremental,
// global and relative states (docs/sgd.md §1.12) from the same start on each input: chi2 and the worst
// single constraint against iterations and time, and the cost of one constraint update against N on
// generated Manhattan worlds (interleaved repetitions). See olson2006.h.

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
#include "loopbench/experiments/run_support.h"
#include "loopbench/io/format.h"
#include "loopbench/model/chi2.h"
#include "loopbench/model/residuals.h"
#include "loopbench/report/provenance.h"
#include "loopbench/sgd/olson.h"
#include "loopbench/sim/manhattan.h"
#include "olson2006.h"

namespace loopbench::olson2006 {
namespace {

using nlohmann::json;
using State = SgdOptions::State;
constexpr State kStates[] = {State::kIncremental, State::kGlobal, State::kRelative};

std::vector<double> EdgeChi2(const Problem2D& p) {
  std::vector<double> chi2;
  chi2.reserve(p.edges.size());
  for (const PoseEdge& e : p.edges) {
    const Vector3 r = PoseEdgeError(p.poses[e.from].estimate, p.poses[e.to].estimate, e.measurement);
    chi2.push_back(r.dot(e.information * r));
  }
  return chi2;
}

// Keeps about 20 rows per decade of iterations, and the last.
json Thin(const json& rows) {
  json thin = json::array();
  double next = 0.0;
  for (size_t i = 0; i < rows.size(); ++i) {
    if (static_cast<double>(i) >= next || i + 1 == rows.size()) {
      thin.push_back(rows[i]);
      next = std::max(next + 1.0, std::floor(static_cast<double>(i) * 1.122));
    }
  }
  return thin;
}

// One state on one input: the full trace with the worst constraint per row, and its summary.
json RunState(State state, const Problem2D& start, double chi2_star, const Options& o) {
  Problem2D p = start;
  const std::vector<double> initial = EdgeChi2(p);
  json rows = json::array();
  SgdOptions sgd;
  sgd.state = state;
  sgd.stopping.max_seconds = o.state_space_seconds;
  sgd.stopping.max_iterations = o.state_space_max_iterations;
  double peak_increase = 0.0;
  int peak_iteration = 0;
  std::vector<TracePoint> trace;  // as observed, for TimesToLevels
  sgd.stopping.observer = [&](const TracePoint& t) {
    trace.push_back(t);
    const std::vector<double> now = EdgeChi2(p);
    double worst = 0.0, increase = 0.0;
    for (size_t e = 0; e < now.size(); ++e) {
      worst = std::max(worst, now[e]);
      increase = std::max(increase, now[e] - initial[e]);
    }
    if (increase > peak_increase) peak_increase = increase, peak_iteration = t.iteration;
    rows.push_back({{"iteration", t.iteration},
                    {"seconds", t.seconds},
                    {"chi2", t.chi2},
                    {"max_edge_chi2", worst},
                    {"max_edge_mahalanobis", std::sqrt(worst)},
                    {"max_edge_chi2_increase", increase}});
  };
  const IterativeSummary s = SolveSgd(sgd, &p);
  int increases = 0;
  double highest = 0.0;
  for (size_t i = 1; i < rows.size(); ++i) {
    increases += rows[i]["chi2"].get<double>() > rows[i - 1]["chi2"].get<double>();
    highest = std::max(highest, rows[i]["chi2"].get<double>());
  }
  const double edges = static_cast<double>(std::max<size_t>(1, p.edges.size()));
  return {{"state", ToString(state)},
          {"iterations", s.iterations},
          {"seconds", s.seconds},
          {"stop_reason", s.stop_reason},
          {"final_chi2", s.final_chi2},
          {"final_over_chi2_star", s.final_chi2 / chi2_star},
          {"time_to_level", TimesToLevels(trace, chi2_star)},
          {"chi2_increases", increases},
          {"highest_chi2_after_start", highest},
          {"max_edge_chi2_start", rows.front()["max_edge_chi2"]},
          {"max_edge_chi2_final", rows.back()["max_edge_chi2"]},
          {"peak_max_edge_chi2_increase", peak_increase},
          {"peak_increase_iteration", peak_iteration},
          {"microseconds_per_constraint", 1e6 * s.seconds / std::max(1, s.iterations) / edges},
          {"trace", Thin(rows)},
          {"trace_thinned", "about 20 rows per decade of iterations, and the last"}};
}

json Study(const std::string& name, const Problem2D& start, const std::string& path,
           std::optional<std::uint64_t> seed, const Options& o) {
  Problem2D optimum = start;
  GroundTruthOptions gt;
  gt.initialisations = GroundTruthOptions::Best();
  gt.max_iterations = 1000;
  const double chi2_star = SolveGroundTruth(gt, &optimum).best().final_chi2;
  const std::vector<double> at_optimum = EdgeChi2(optimum);
  json r = {{"input", name},
            {"poses", start.poses.size()},
            {"edges", start.edges.size()},
            {"chi2_star", chi2_star},
            {"max_edge_chi2_at_optimum", *std::max_element(at_optimum.begin(), at_optimum.end())},
            {"initial_chi2", Chi2(start)}};
  for (State state : kStates) r["states"][ToString(state)] = RunState(state, start, chi2_star, o);
  r["options"] = ToJson(o);
  r["provenance"] = CollectProvenance({path, seed, o.command_line});
  return r;
}

// Seconds per constraint update against N: a few passes from dead reckoning on Manhattan worlds, the
// sizes and states interleaved and repeated, the median kept; log-log slope per state.
json Scaling(const Options& o) {
  std::vector<ManhattanWorld> worlds;
  for (int n : o.state_space_sizes) {
    ManhattanOptions m;
    m.poses = n;
    m.seed = o.seed;
    worlds.push_back(GenerateManhattan(m));
  }
  // The relative state's work per constraint is its span b - a (and the poses it recomposes).
  json mean_span = json::array();
  for (const ManhattanWorld& w : worlds) {
    double spans = 0.0;
    for (const PoseEdge& e : w.problem.edges) spans += std::abs(e.to - e.from);
    mean_span.push_back(spans / static_cast<double>(w.problem.edges.size()));
  }
  std::map<std::string, std::vector<std::vector<double>>> samples;  // state -> size -> repetitions
  for (int rep = 0; rep < 3; ++rep) {
    for (size_t w = 0; w < worlds.size(); ++w) {
      for (State state : kStates) {
        Problem2D p = worlds[w].problem;
        SgdOptions sgd;
        sgd.state = state;
        sgd.stopping.max_iterations = o.state_space_scaling_iterations;
        const IterativeSummary s = SolveSgd(sgd, &p);
        auto& per_size = samples[ToString(state)];
        per_size.resize(worlds.size());
        per_size[w].push_back(s.seconds / s.iterations / static_cast<double>(p.edges.size()));
      }
    }
  }
  json out = {{"sizes", o.state_space_sizes},
              {"mean_span", mean_span},
              {"iterations_per_run", o.state_space_scaling_iterations},
              {"repetitions", 3},
              {"order", "repetition, then size, then state (interleaved)"}};
  for (auto& [state, per_size] : samples) {
    std::vector<double> median;
    for (auto& v : per_size) {
      std::sort(v.begin(), v.end());
      median.push_back(v[v.size() / 2]);
    }
    // Least-squares slope of log(time) on log(N).
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    const double k = static_cast<double>(median.size());
    for (size_t i = 0; i < median.size(); ++i) {
      const double x = std::log(o.state_space_sizes[i]), y = std::log(median[i]);
      sx += x, sy += y, sxx += x * x, sxy += x * y;
    }
    out["states"][state] = {{"microseconds_per_constraint", json::array()},
                            {"loglog_slope", (k * sxy - sx * sy) / (k * sxx - sx * sx)}};
    for (double m : median) out["states"][state]["microseconds_per_constraint"].push_back(1e6 * m);
    out["states"][state]["ratio_to_incremental"] = json::array();
  }
  for (auto& [state, s] : out["states"].items())
    for (size_t i = 0; i < o.state_space_sizes.size(); ++i)
      s["ratio_to_incremental"].push_back(
          s["microseconds_per_constraint"][i].get<double>() /
          out["states"]["incremental"]["microseconds_per_constraint"][i].get<double>());
  out["options"] = ToJson(o);
  out["provenance"] = CollectProvenance({"", o.seed, o.command_line});
  return out;
}

}  // namespace

std::string RunStateSpace(const Options& o) {
  const std::filesystem::path dir = experiments::OutputDirectory(o.out_dir);
  std::ostringstream md;
  md.precision(4);
  md << "| input | state | chi2 / chi2* at end (iterations, s) | to 10x | to 2x | to 1.1x | chi2 rises | "
        "worst edge chi2: start, end | largest rise of one edge | us per constraint |\n"
     << "|---|---|---|---|---|---|---|---|---|---|\n";
  auto add = [&](const json& r) {
    experiments::WriteJson(dir / ("state_space_" + r["input"].get<std::string>() + ".json"), r);
    for (State state : kStates) {
      const json& s = r["states"][ToString(state)];
      md << "| " << r["input"].get<std::string>() << " | " << ToString(state) << " | "
         << s["final_over_chi2_star"].get<double>() << " (" << s["iterations"].get<int>() << ", "
         << s["seconds"].get<double>() << ") | " << LevelCells(s["time_to_level"]) << " | "
         << s["chi2_increases"].get<int>() << " | " << s["max_edge_chi2_start"].get<double>() << ", "
         << s["max_edge_chi2_final"].get<double>() << " | " << s["peak_max_edge_chi2_increase"].get<double>()
         << " (iteration " << s["peak_increase_iteration"].get<int>() << ") | "
         << s["microseconds_per_constraint"].get<double>() << " |\n";
    }
  };
  if (o.generated) {
    ManhattanOptions m;
    m.poses = o.poses;
    m.seed = o.seed;
    ManhattanWorld world = GenerateManhattan(m);
    std::ostringstream name;
    name << "manhattan" << o.poses << "_seed" << o.seed;
    add(Study(name.str(), world.problem, "", o.seed, o));
  }
  for (const std::string& f : o.files) {
    add(Study(std::filesystem::path(f).stem().string(), ReadProblemFile(f, DetectFileFormat(f)), f,
              std::nullopt, o));
  }
  if (!o.state_space_sizes.empty()) {
    const json scaling = Scaling(o);
    experiments::WriteJson(dir / "state_space_scaling.json", scaling);
    md << "\n| state | N | us per constraint | ratio to incremental |\n|---|---|---|---|\n";
    for (State state : kStates) {
      const json& s = scaling["states"][ToString(state)];
      for (size_t i = 0; i < o.state_space_sizes.size(); ++i)
        md << "| " << ToString(state) << " | " << o.state_space_sizes[i] << " | "
           << s["microseconds_per_constraint"][i].get<double>() << " | "
           << s["ratio_to_incremental"][i].get<double>() << " |\n";
      md << "| " << ToString(state) << " | log-log slope | " << s["loglog_slope"].get<double>() << " | |\n";
    }
  }
  std::ofstream(dir / "state_space_summary.md") << md.str();
  return md.str();
}

}  // namespace loopbench::olson2006
