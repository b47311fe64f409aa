// olson_panels: the map panels of Olson, Leonard & Teller's figure (input, ground truth, Gauss-Seidel, MLR,
// SGD) at equal time budgets, from a comparison JSON written by experiments/olson2006. The engines are
// deterministic per iteration, so each panel is recomputed by running the iteration count at which the
// recorded run reached its budget, and its chi2 is checked against the recorded one: no stored estimates
// and no quiet machine needed. Files, layout and exit status: docs/figures.md §(a) Olson 2006 panels.

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "loopbench/ceres/ground_truth.h"
#include "loopbench/io/format.h"
#include "loopbench/model/chi2.h"
#include "loopbench/model/input_error.h"
#include "loopbench/plots/frames.h"
#include "loopbench/plots/osmesa_renderer.h"
#include "loopbench/plots/png.h"
#include "loopbench/plots/scene.h"
#include "loopbench/engine/registry.h"
#include "loopbench/report/provenance.h"
#include "loopbench/sim/manhattan.h"

namespace loopbench {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

struct Options {
  std::string comparison;
  std::string out_dir;
  std::vector<double> budgets;  // default: a twentieth of the run's budget, rounded down to 1, 2 or 5
                                // x 10^k s, and the whole budget (20 s runs: 1 s and 20 s)
  int size = 600;
  std::string command_line;
};

struct Panel {
  std::string file, title, engine;
  int row = 0, column = 0;
  Problem2D estimate;
  json record = json::object();
};

json ReadJson(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path, 0, "cannot open");
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    throw InputError(path, 0, e.what());
  }
}

std::string Format(const char* format, double value) {
  char text[64];
  std::snprintf(text, sizeof text, format, value);
  return text;
}

// The problem the comparison started from, and the reference (truth or Ceres' optimum).
void Rebuild(const json& c, const std::string& source, Problem2D* input, Problem2D* reference,
             std::string* reference_title) {
  const std::string path = c["provenance"]["input"].get<std::string>();
  if (path.empty()) {
    ManhattanOptions m;
    m.poses = c["options"]["poses"].get<int>();
    m.seed = c["options"]["seed"].get<std::uint64_t>();
    ManhattanWorld world = GenerateManhattan(m);
    *input = world.problem;
    *reference = std::move(world.problem);
    for (size_t i = 0; i < reference->poses.size(); ++i) reference->poses[i].estimate = world.true_poses[i];
    *reference_title = "Ground truth";
  } else {
    if (!fs::exists(path)) throw InputError(path, 0, "input of " + source + " not found");
    *input = ReadProblemFile(path, DetectFileFormat(path));
    *reference = *input;
    GroundTruthOptions gt;
    gt.initialisations = GroundTruthOptions::Best();
    gt.max_iterations = 1000;
    SolveGroundTruth(gt, reference);
    *reference_title = "Optimum (Ceres)";
  }
  const double recorded = c["initial_chi2"].get<double>(), now = Chi2(*input);
  if (std::abs(now - recorded) > 1e-9 * recorded)
    throw InputError(source, 0,
                     "the rebuilt input's chi2 " + std::to_string(now) +
                         " is not the recorded initial chi2 " + std::to_string(recorded));
}

// Runs `engine` from `input` up to the largest wanted iteration, keeping the estimate at each wanted one.
std::map<int, Problem2D> Snapshots(const std::string& engine, const Problem2D& input,
                                   const std::vector<int>& wanted) {
  std::map<int, Problem2D> kept;
  Problem2D p = input;
  StoppingRule stopping;
  stopping.max_iterations = *std::max_element(wanted.begin(), wanted.end());
  stopping.observer = [&](const TracePoint& t) {
    if (std::find(wanted.begin(), wanted.end(), t.iteration) != wanted.end()) kept[t.iteration] = p;
  };
  EngineOptions options;
  options.SetStopping(stopping);
  // SGD moves its final map rigidly so the gauge pose stays put; the snapshots are taken before that, which
  // is the same map whenever the gauge is the lowest-id pose (Manhattan, M3500).
  RunEngine(engine, options, &p);
  return kept;
}

Bounds Union(const std::vector<Panel>& panels, size_t first) {
  Bounds b{0, 0, -1, -1};
  for (size_t i = first; i < panels.size(); ++i) {
    const Bounds s = SceneBounds(MapSceneFromProblem(panels[i].estimate));
    if (s.empty()) continue;
    b.Extend(Vector2(s.min_x, s.min_y));
    b.Extend(Vector2(s.max_x, s.max_y));
  }
  return b;
}

int Run(const Options& o) {
  const json c = ReadJson(o.comparison);
  const std::string name = c["input"].get<std::string>();
  std::vector<double> budgets = o.budgets;
  if (budgets.empty()) {
    const double whole = c["options"]["seconds_per_engine"].get<double>();
    const double decade = std::pow(10.0, std::floor(std::log10(whole / 20.0)));
    const double mantissa = whole / 20.0 / decade;
    budgets = {decade * (mantissa >= 5 - 1e-9 ? 5 : mantissa >= 2 - 1e-9 ? 2 : 1), whole};
  }
  Problem2D input, reference;
  std::string reference_title;
  Rebuild(c, o.comparison, &input, &reference, &reference_title);

  std::vector<Panel> panels;
  panels.push_back({"input.png", "Input (dead reckoning)", "", 0, 0, input});
  panels.back().record["chi2"] = Chi2(input);
  panels.push_back({"reference.png", reference_title, "", 0, 1, reference});
  panels.back().record["chi2"] = Chi2(reference);

  const std::map<std::string, std::string> titles = {
      {"gauss-seidel", "Gauss-Seidel"}, {"mlr", "Multi-level relaxation"}, {"sgd", "SGD (Olson)"}};
  int column = 2;
  for (const char* engine : {"gauss-seidel", "mlr", "sgd"}) {
    const json& trace = c["engines"][engine]["trace"];
    std::vector<int> wanted;
    std::vector<json> rows;
    for (double budget : budgets) {
      json row = trace.back();  // stopped before the budget (an iteration cap): its final state
      for (const json& t : trace)
        if (t["seconds"].get<double>() >= budget) {
          row = t;
          break;
        }
      row["budget_seconds"] = budget;
      rows.push_back(row);
      wanted.push_back(row["iteration"].get<int>());
    }
    std::map<int, Problem2D> kept = Snapshots(engine, input, wanted);
    for (size_t r = 0; r < rows.size(); ++r) {
      Panel panel;
      const int iteration = rows[r]["iteration"].get<int>();
      panel.estimate = kept.at(iteration);
      panel.engine = engine;
      panel.row = static_cast<int>(r);
      panel.column = column;
      panel.file = std::string(engine) + "_" + Format("%g", budgets[r]) + "s.png";
      panel.title = titles.at(engine) + ", " + Format("%g", budgets[r]) + " s budget";
      const double recorded = rows[r]["chi2"].get<double>(), now = Chi2(panel.estimate);
      panel.record = {
          {"budget_seconds", budgets[r]}, {"seconds", rows[r]["seconds"]},
          {"iteration", iteration},       {"chi2", now},
          {"chi2_recorded", recorded},    {"chi2_relative_difference", std::abs(now - recorded) / recorded}};
      if (std::abs(now - recorded) > 1e-6 * recorded)
        std::cerr << "olson_panels: " << name << " " << engine << " after " << iteration
                  << " iterations: chi2 " << now << ", recorded " << recorded << "\n";
      panels.push_back(std::move(panel));
    }
    ++column;
  }

  fs::create_directories(o.out_dir);
  const Bounds shared = Union(panels, 1);
  std::map<std::string, std::string> text =
      ProvenanceText(CollectProvenance({"", std::nullopt, o.command_line}));
  text["comparison"] = o.comparison;
  text["Renderer"] = OsmesaVersion();
  json manifest = {{"input", name},
                   {"chi2_star", c["chi2_star"]},
                   {"comparison", o.comparison},
                   {"budgets_seconds", budgets},
                   {"rows", budgets.size()},
                   {"columns", 5},
                   {"provenance", c["provenance"]},
                   {"panels", json::array()}};
  for (size_t i = 0; i < panels.size(); ++i) {
    Panel& p = panels[i];
    MapScene scene = MapSceneFromProblem(p.estimate);
    DrawMapOptions draw;
    draw.width = draw.height = o.size;
    if (i > 0) draw.content = shared;
    OsmesaRenderer renderer;
    MapLegend legend;
    const Image image = DrawMap(scene, renderer, draw, &legend);
    std::map<std::string, std::string> chunks = text;
    chunks.merge(legend.TextChunks());
    chunks["Caption"] = name + ": " + p.title;
    chunks["panel"] = p.record.dump();
    WritePng(image, (fs::path(o.out_dir) / p.file).string(), chunks);
    json entry = p.record;
    entry["file"] = p.file;
    entry["title"] = p.title;
    entry["engine"] = p.engine;
    entry["row"] = p.row;
    entry["column"] = p.column;
    entry["scale_bar_metres"] = legend.scale_bar_metres;
    manifest["panels"].push_back(entry);
  }
  std::ofstream(fs::path(o.out_dir) / "panels.json") << manifest.dump(1) << "\n";
  return 0;
}

}  // namespace
}  // namespace loopbench

int main(int argc, char** argv) {
  loopbench::Options o;
  for (int i = 0; i < argc; ++i) o.command_line.append(i ? " " : "").append(argv[i]);
  CLI::App app{
      "Olson 2006 map panels (input, ground truth, GS, MLR, SGD at equal time budgets) from a "
      "comparison JSON of experiments/olson2006."};
  app.add_option("--comparison", o.comparison, "comparison_<input>.json")->required();
  app.add_option("--out-dir", o.out_dir, "Directory for the panel PNGs and panels.json")->required();
  app.add_option("--budgets", o.budgets,
                 "Time budgets in seconds, one panel row each (default: 1/20 of the run's, and all of it)")
      ->delimiter(',');
  app.add_option("--size", o.size, "Panel width and height in pixels")
      ->check(CLI::Range(64, 4096))
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  for (double b : o.budgets)
    if (!(b > 0)) {
      std::cerr << "olson_panels: budgets must be positive\n";
      return 2;
    }
  try {
    return loopbench::Run(o);
  } catch (const loopbench::InputError& e) {
    std::cerr << "olson_panels: error: " << e.what() << "\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "olson_panels: error: " << e.what() << "\n";
    return 1;
  }
}
