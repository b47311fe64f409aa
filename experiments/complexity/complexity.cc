#include "complexity.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <tuple>

#include "loopbench/experiments/run_support.h"
#include "loopbench/model/invalid.h"
#include "loopbench/report/json_fields.h"
#include "loopbench/report/provenance.h"
#include "summary.h"
#include "worlds.h"

namespace loopbench::complexity {
namespace {

using nlohmann::json;

// One pass over the world: its size, and how long generating it takes (not charged to any engine).
json CountWorld(const WorldSpec& spec) {
  const auto t0 = std::chrono::steady_clock::now();
  std::unique_ptr<StepSource> stream = OpenWorld(spec);
  Step w;
  int n = 0, steps = 0, first_level = 0, last_level = 0, level_changes = 0;
  std::int64_t observations = 0;
  while (stream->Next(&w)) {
    if (steps == 0) first_level = last_level = w.level;
    if (w.level != last_level) ++level_changes, last_level = w.level;
    ++steps;
    observations += static_cast<std::int64_t>(w.observations.size());
    n = LandmarksAfter(w, n);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return {{"n_landmarks", n},
          {"p_steps", steps - 1},
          {"poses", steps},
          {"observations", observations},
          {"m_measurement_rows", 2 * observations},
          {"level_changes", level_changes},
          {"first_level", first_level},
          {"generation_seconds", seconds}};
}

// (x, y) of a series over the worlds of one kind ("all": every kind): x at `x_pointer`, y at `y_pointer`,
// where both are numbers (and the flag at `require`, when given, is true).
void Collect(const json& worlds, const std::string& kind, const char* x_pointer, const char* y_pointer,
             const char* require, std::vector<double>* x, std::vector<double>* y) {
  const json::json_pointer px(x_pointer), py(y_pointer);
  for (const json& w : worlds) {
    if (kind != "all" && w["kind"] != kind) continue;
    if (!w.contains(px) || !w.contains(py) || !w.at(px).is_number() || !w.at(py).is_number()) continue;
    if (require && !(w.contains(json::json_pointer(require)) && w.at(json::json_pointer(require)) == true))
      continue;
    x->push_back(w.at(px).get<double>());
    y->push_back(w.at(py).get<double>());
  }
}

json FitJson(const std::string& what, const std::string& unit, const std::vector<double>& x,
             const std::vector<double>& y, const std::string& against = "n") {
  const PowerFit f = FitPower(x, y);
  json j = {{"series", what}, {"unit", unit}, {"against", against}, {"points", f.points}, {"x", x}, {"y", y}};
  if (f.points >= 2) {
    j["exponent"] = f.exponent;
    j["coefficient"] = f.coefficient;
    j["r2"] = f.r2;
  } else {
    j["exponent"] = nullptr;
    j["note"] = "fewer than two worlds";
  }
  return j;
}

// The fit of an engine's binned step times against n within its largest complete run (null: none).
json WithinRun(const json& worlds, const std::string& engine, const std::string& profile,
               const std::string& label) {
  for (auto it = worlds.rbegin(); it != worlds.rend(); ++it) {
    if (!it->contains(engine) || !(*it)[engine].value("complete", false)) continue;
    const json& p = (*it)[engine][profile];
    std::vector<double> xs, ys;
    for (size_t i = 0; i < p["n"].size(); ++i) {
      if (p["n"][i].get<double>() < 30) continue;
      xs.push_back(p["n"][i]);
      ys.push_back(p["mean_step_ms"][i]);
    }
    json f = FitJson(label + (*it)["world"].get<std::string>(), "ms", xs, ys, "n at the step (binned)");
    f["worlds"] = (*it)["world"];
    return f;
  }
  return nullptr;
}

// The quality column on one world (loopbench/experiments/map_quality.h): every complete map against the
// optimum.
json WorldQuality(const WorldSpec& spec, int n, const Options& o, const EngineResult& treemap,
                  const EngineResult& ekf, const EngineResult& cekf, const EngineResult& ceres) {
  if (!o.run_quality) return {{"skipped", "--no-quality"}};
  if (n > o.quality.max_landmarks)
    return {{"skipped", "n > quality max_landmarks = " + std::to_string(o.quality.max_landmarks) +
                            " (no batch solve to the optimum)"}};
  const Problem2D problem = BuildProblem(spec, nullptr);
  const Problem2D truth = BuildTruth(spec, problem);
  std::vector<Vector2> dead_reckoning;
  for (const PointVertex& v : problem.points) dead_reckoning.push_back(v.estimate);
  std::vector<experiments::QualityCandidate> c;
  if (ceres.solution) c.push_back({"ml", ceres.landmarks, ceres.solution.get()});
  if (ekf.complete) c.push_back({"ekf", ekf.landmarks});
  if (cekf.complete) c.push_back({"cekf", cekf.landmarks});
  if (treemap.complete) c.push_back({"treemap", treemap.landmarks});
  c.push_back({"dead_reckoning", dead_reckoning, &problem});
  experiments::QualityOptions q = o.quality;
  q.progress = "complexity";
  return experiments::QualityTable(problem, &truth, c, q);
}

}  // namespace

Options Options::Quick() {
  Options o;
  o.worlds = {"building:100", "building:200", "building:400"};
  o.ekf.max_seconds = 10;
  o.cekf.max_seconds = 10;
  o.ceres_max_seconds = 10;
  o.quick = true;
  return o;
}

bool Options::IsValid(std::string* error) const {
  if (worlds.empty()) return Invalid(error, "no world to run");
  for (const std::string& w : worlds) {
    try {
      ParseWorldSpec(w, 0);
    } catch (const std::invalid_argument& e) {
      return Invalid(error, e.what());
    }
  }
  if (out_dir.empty()) return Invalid(error, "out_dir must be given");
  if (ekf.max_landmarks < 1 || !(ekf.max_seconds > 0)) return Invalid(error, "EKF budget must be positive");
  if (cekf.max_landmarks < 1 || !(cekf.max_seconds > 0))
    return Invalid(error, "CEKF budget must be positive");
  if (cekf.max_area_landmarks < 0 || cekf.keep_recent_steps < 0)
    return Invalid(error, "CEKF area rule must be >= 0");
  if (!(ceres_max_seconds > 0) || ceres_max_iterations < 1)
    return Invalid(error, "Ceres budget must be positive");
  if (!(treemap.sparsification_distance >= 0)) return Invalid(error, "sparsification_distance must be >= 0");
  if (quality.max_landmarks < 0 || quality.max_iterations < 1 || quality.profile_iterations < 1)
    return Invalid(error, "quality budget must be positive");
  return true;
}

LOOPBENCH_JSON_FIELDS(Options, seed, million_seed, worlds, out_dir, run_ekf, run_cekf, run_ceres,
                      ceres_max_seconds, ceres_max_iterations, run_quality, quick)

json ToJson(const Options& o) {
  json j = o;
  j["treemap"] = {{"sparsification_distance", o.treemap.sparsification_distance},
                  {"memory_every", o.treemap.memory_every}};
  j["ekf"] = {{"max_landmarks", o.ekf.max_landmarks}, {"max_seconds", o.ekf.max_seconds}};
  j["cekf"] = {{"max_landmarks", o.cekf.max_landmarks},
               {"max_seconds", o.cekf.max_seconds},
               {"max_area_landmarks", o.cekf.max_area_landmarks},
               {"keep_recent_steps", o.cekf.keep_recent_steps}};
  j["quality"] = {{"max_landmarks", o.quality.max_landmarks},
                  {"max_iterations", o.quality.max_iterations},
                  {"profile_iterations", o.quality.profile_iterations}};
  return j;
}

PowerFit FitPower(const std::vector<double>& x, const std::vector<double>& y) {
  std::vector<double> lx, ly;
  for (size_t i = 0; i < std::min(x.size(), y.size()); ++i) {
    if (x[i] > 0 && y[i] > 0) lx.push_back(std::log(x[i])), ly.push_back(std::log(y[i]));
  }
  PowerFit f;
  f.points = static_cast<int>(lx.size());
  if (f.points < 2) return f;
  const double k = static_cast<double>(lx.size());
  double mx = 0, my = 0;
  for (size_t i = 0; i < lx.size(); ++i) mx += lx[i] / k, my += ly[i] / k;
  double sxx = 0, sxy = 0, syy = 0;
  for (size_t i = 0; i < lx.size(); ++i) {
    sxx += (lx[i] - mx) * (lx[i] - mx), sxy += (lx[i] - mx) * (ly[i] - my),
        syy += (ly[i] - my) * (ly[i] - my);
  }
  if (sxx <= 0) return f;
  f.exponent = sxy / sxx;
  f.coefficient = std::exp(my - f.exponent * mx);
  f.r2 = syy > 0 ? sxy * sxy / (sxx * syy) : 1.0;
  return f;
}

std::string Run(const Options& o) {
  const std::filesystem::path dir = experiments::OutputDirectory(o.out_dir);
  json worlds = json::array();
  std::string ekf_skip, cekf_skip, ceres_skip_world;
  double ceres_prev_seconds = 0, ceres_prev_n = 0;
  for (const std::string& text : o.worlds) {
    WorldSpec spec = ParseWorldSpec(text, o.seed);
    if (spec.kind == "million") spec.seed = o.million_seed;
    json w = {{"world", spec.Id()}, {"kind", spec.kind}, {"seed", spec.seed}};
    experiments::Progress("complexity", spec.Id() + ": counting");
    w["counts"] = CountWorld(spec);
    const int n = w["counts"]["n_landmarks"];
    w["n"] = n;
    experiments::Progress("complexity", spec.Id() + ": treemap (n = " + std::to_string(n) + ")");
    const EngineResult treemap = RunTreemap(spec, o.treemap);
    w["treemap"] = treemap.json;

    // A filter runs until a world is too large for it or it hits its budget; the larger worlds then say why
    // it was skipped.
    auto run_filter = [&](const char* name, const char* label, bool run, int max_landmarks, std::string* skip,
                          auto&& runner) {
      EngineResult r;
      if (!run) {
        w[name] = {{"skipped", std::string("--no-") + name}};
      } else if (!skip->empty()) {
        w[name] = {{"skipped", *skip}};
      } else if (n > max_landmarks) {
        *skip = "n > max_landmarks = " + std::to_string(max_landmarks);
        w[name] = {{"skipped", *skip}};
      } else {
        experiments::Progress("complexity", spec.Id() + ": " + name);
        r = runner();
        w[name] = r.json;
        if (!r.complete) *skip = std::string("the ") + label + " hit its budget on " + spec.Id();
      }
      return r;
    };
    const EngineResult ekf = run_filter("ekf", "EKF", o.run_ekf, o.ekf.max_landmarks, &ekf_skip,
                                        [&] { return RunEkf(spec, o.ekf); });
    const EngineResult cekf = run_filter("cekf", "CEKF", o.run_cekf, o.cekf.max_landmarks, &cekf_skip,
                                         [&] { return RunCekf(spec, o.cekf); });
    // The CEKF's map after its final global update is the EKF's (tests/cekf_test.cc): rounding only.
    if (ekf.complete && cekf.complete)
      w["cekf"]["map_difference_to_ekf"] = MapDifference(cekf.landmarks, ekf.landmarks);

    EngineResult ceres;
    const double predicted = ceres_prev_n > 0 ? ceres_prev_seconds * std::pow(n / ceres_prev_n, 1.5) : 0.0;
    if (!o.run_ceres) {
      w["ceres"] = {{"skipped", "--no-ceres"}};
    } else if (!ceres_skip_world.empty() || predicted > o.ceres_max_seconds) {
      if (ceres_skip_world.empty()) ceres_skip_world = spec.Id();
      w["ceres"] = {
          {"skipped",
           "predicted above ceres_max_seconds (from the last solved world, n^1.5) since " + ceres_skip_world},
          {"predicted_seconds", predicted}};
    } else {
      experiments::Progress("complexity", spec.Id() + ": ceres");
      ceres = RunCeres(spec, o.ceres_max_iterations);
      w["ceres"] = ceres.json;
      ceres_prev_seconds = ceres.json["cpu_seconds"];
      ceres_prev_n = n;
    }
    // Against Ceres' optimum only when Ceres converged (else it is not the optimum).
    if (ceres.complete && ceres.json.value("converged", false)) {
      if (treemap.complete)
        w["treemap"]["map_difference_to_ceres"] = MapDifference(treemap.landmarks, ceres.landmarks);
      if (ekf.complete) w["ekf"]["map_difference_to_ceres"] = MapDifference(ekf.landmarks, ceres.landmarks);
      if (cekf.complete)
        w["cekf"]["map_difference_to_ceres"] = MapDifference(cekf.landmarks, ceres.landmarks);
    }
    experiments::Progress("complexity", spec.Id() + ": quality");
    w["quality"] = WorldQuality(spec, n, o, treemap, ekf, cekf, ceres);
    worlds.push_back(w);
  }

  // Each fit's points also go to "series" under a key, for the charts (plots/charts/specs/complexity_*.json).
  json fits = json::array(), series = json::object();
  auto add = [&](const std::string& key, json f) {
    series[key] = {{"x", f["x"]}, {"y", f["y"]}};
    f["key"] = key;
    fits.push_back(std::move(f));
  };
  // Over every world, and over each kind's alone (the building prefixes and the million tours are different
  // worlds: observations per step, steps per landmark) when it has at least two points.
  auto fit = [&](const std::string& key, const std::string& what, const std::string& unit, const char* x,
                 const char* y, const std::string& against = "n", const char* require = nullptr) {
    size_t fits_all_size = 0;
    for (const char* kind : {"all", "building", "million"}) {
      std::vector<double> xs, ys;
      Collect(worlds, kind, x, y, require, &xs, &ys);
      // A kind's own fit only when it has two points and is not every world.
      if (std::string(kind) != "all" && (xs.size() < 2 || xs.size() == fits_all_size)) continue;
      if (std::string(kind) == "all") fits_all_size = xs.size();
      json f = FitJson(what, unit, xs, ys, against);
      f["worlds"] = kind;
      add(std::string(kind) == "all" ? key : key + "_" + kind, f);
    }
  };
  fit("treemap_median_step_ms", "treemap median step", "ms", "/n", "/treemap/median_step_ms");
  fit("treemap_p90_step_ms", "treemap p90 step", "ms", "/n", "/treemap/p90_step_ms");
  fit("treemap_slowest_step_ms", "treemap slowest step", "ms", "/n", "/treemap/slowest_step_ms");
  fit("treemap_full_estimate_ms", "treemap full estimate", "ms", "/n", "/treemap/full_estimate_ms");
  fit("treemap_memory_bytes", "treemap memory", "bytes", "/n", "/treemap/memory_bytes");
  fit("ekf_step_ms", "EKF step at the final n (mean of the last 10 %)", "ms", "/ekf/landmarks_reached",
      "/ekf/late_mean_step_ms");
  fit("ekf_covariance_bytes", "EKF covariance memory", "bytes", "/ekf/landmarks_reached",
      "/ekf/summary/covariance_bytes");
  fit("cekf_local_step_ms", "CEKF local step at the final n (mean of the last 10 %)", "ms",
      "/cekf/landmarks_reached", "/cekf/late_mean_local_step_ms");
  fit("cekf_switch_step_ms", "CEKF step with a global update at the final n (mean of the last 10 %)", "ms",
      "/cekf/landmarks_reached", "/cekf/late_mean_switch_step_ms");
  fit("cekf_storage_bytes", "CEKF storage (covariance and auxiliaries)", "bytes", "/cekf/landmarks_reached",
      "/cekf/storage_bytes");
  fit("cekf_auxiliary_bytes", "CEKF auxiliaries (largest)", "bytes", "/cekf/landmarks_reached",
      "/cekf/max_auxiliary_bytes");
  // Ceres: converged solves only (a solve stopped by the iteration cap times the cap, not the problem).
  fit("ceres_solve_ms", "Ceres batch solve", "ms", "/n", "/ceres/cpu_ms", "n", "/ceres/converged");
  // Ceres against the number of variables (n + p in the seed's notation).
  fit("ceres_solve_ms_by_variables", "Ceres batch solve", "ms", "/ceres/variables", "/ceres/cpu_ms",
      "variables (3 p + 2 n)", "/ceres/converged");
  // Within one run: step time against the state size as it grows (largest complete run, bins with n >= 30
  // so that the constant per-step overhead does not dominate): the EKF's steps, the CEKF's global updates.
  for (const auto& [engine, profile, label, key] :
       {std::tuple{"ekf", "profile", "EKF step within the run on ", "ekf_step_ms_within_run"},
        std::tuple{"cekf", "switch_profile", "CEKF step with a global update within the run on ",
                   "cekf_switch_step_ms_within_run"}}) {
    json f = WithinRun(worlds, engine, profile, label);
    if (!f.is_null()) add(key, f);
  }

  json result = {{"experiment", "complexity"},
                 {"provenance", CollectProvenance({"", std::nullopt, o.command_line})},
                 {"options", ToJson(o)},
                 {"worlds", worlds},
                 {"fits", fits},
                 {"series", series}};
  const std::string md = SummaryMarkdown(result);
  {
    std::ofstream out(dir / "complexity.json");
    if (!out) throw std::runtime_error("cannot write " + (dir / "complexity.json").string());
    out << result.dump(1) << "\n";
  }
  {
    std::ofstream out(dir / "summary.md");
    if (!out) throw std::runtime_error("cannot write " + (dir / "summary.md").string());
    out << md;
  }
  return md;
}

}  // namespace loopbench::complexity
