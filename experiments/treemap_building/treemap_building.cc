#include "treemap_building.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "analysis.h"
#include "building_quality.h"
#include "loopbench/ceres/ground_truth.h"
#include "loopbench/experiments/run_support.h"
#include "loopbench/io/format.h"
#include "loopbench/model/chi2.h"
#include "loopbench/model/input_error.h"
#include "loopbench/model/invalid.h"
#include "loopbench/report/json_fields.h"
#include "loopbench/report/provenance.h"
#include "loopbench/sim/building.h"
#include "loopbench/treemap/cost_model.h"
#include "loopbench/treemap/solve.h"
#include "summary.h"
#include "variant.h"

namespace loopbench::treemap_building {
namespace {

using nlohmann::json;

Input LoadInput(const Options& o) {
  Input in;
  if (o.in.empty()) {
    BuildingOptions b;
    b.seed = o.seed;
    b.laps = o.laps;
    b.corridors_first = o.corridors_first;
    BuildingWorld world = GenerateBuilding(b);
    in.name = "building_seed" + std::to_string(o.seed);
    if (o.corridors_first) in.name += "_corridors_first";
    if (o.laps > 1) in.name += "_laps" + std::to_string(o.laps);
    in.problem = std::move(world.problem);
    in.true_poses = std::move(world.true_poses);
    in.true_landmarks = std::move(world.true_landmarks);
    in.seed = o.seed;
    in.world_stats = world.stats.ToJson();
    in.world_stats["options"] = b.ToJson();
    in.plan.emplace();
    in.plan->walls = world.plan.walls;
    in.plan->doors = world.plan.doors;
    return in;
  }
  in.name = std::filesystem::path(o.in).stem().string();
  in.path = o.in;
  in.problem = ReadProblemFile(o.in, DetectFileFormat(o.in));
  if (!o.plan.empty()) in.plan = ReadFloorPlan(o.plan);
  if (!o.truth.empty()) {
    const Problem2D truth = ReadProblemFile(o.truth, DetectFileFormat(o.truth));
    if (truth.poses.size() != in.problem.poses.size() || truth.points.size() != in.problem.points.size())
      throw InputError(o.truth, 0, "the truth does not have the input's vertices");
    for (size_t i = 0; i < truth.poses.size(); ++i) {
      if (truth.poses[i].id != in.problem.poses[i].id)
        throw InputError(o.truth, truth.poses[i].line, "pose id differs");
      in.true_poses.push_back(truth.poses[i].estimate);
    }
    for (size_t j = 0; j < truth.points.size(); ++j) {
      if (truth.points[j].id != in.problem.points[j].id)
        throw InputError(o.truth, truth.points[j].line, "landmark id differs");
      in.true_landmarks.push_back(truth.points[j].estimate);
    }
  }
  return in;
}

json CostModelJson() {
  const std::vector<QrTiming> samples = MeasureQrTimes({4, 8, 12, 16, 24, 32, 48, 64, 96, 128}, 31);
  const TreemapCostModel fit = FitTreemapCostModel(samples), defaults;
  auto coefficients = [](const TreemapCostModel& c) {
    json at = json::object();
    for (int n : {8, 16, 32, 64}) at["c(" + std::to_string(n) + ")_us"] = 1e6 * c(n);
    return json{{"c0", c.c0}, {"c1", c.c1}, {"c2", c.c2}, {"c3", c.c3}, {"values", at}};
  };
  json s = json::array();
  for (const QrTiming& t : samples) s.push_back({{"n", t.n}, {"seconds", t.seconds}});
  return {{"samples", s},
          {"fit_this_machine", coefficients(fit)},
          {"default_used_by_the_runs", coefficients(defaults)},
          {"note",
           "the runs use the default coefficients (the optimiser's decisions then do not depend on the "
           "machine); the fit is recorded for comparison"}};
}

}  // namespace

bool Options::IsValid(std::string* error) const {
  if (!truth.empty() && in.empty()) return Invalid(error, "--truth needs --in");
  if (!plan.empty() && in.empty()) return Invalid(error, "--plan needs --in");
  if (!plan.empty() && frames_dir.empty()) return Invalid(error, "--plan needs --frames");
  if (frames_every < 1) return Invalid(error, "frames_every must be >= 1");
  if (frame_width < 16 || frame_height < 16 || frame_width > 16384 || frame_height > 16384 ||
      frame_width % 2 != 0 || frame_height % 2 != 0)
    return Invalid(error, "frame width and height must be even and in 16..16384");
  if (window < 0) return Invalid(error, "window must be >= 0");
  if (!(sparsification_distance >= 0)) return Invalid(error, "sparsification_distance must be >= 0");
  if (settle_steps < 0) return Invalid(error, "settle_steps must be >= 0");
  if (!(join_factor >= 0)) return Invalid(error, "join_factor must be >= 0");
  if (!(rotate_joined >= 0) || !std::isfinite(rotate_joined))
    return Invalid(error, "rotate_joined must be finite and >= 0");
  if (!(first_pose_variance > 0)) return Invalid(error, "first_pose_variance must be > 0");
  if (repetitions < 0) return Invalid(error, "repetitions must be >= 0");
  if (exact_relinearizations < 0) return Invalid(error, "exact_relinearizations must be >= 0");
  if (series_every < 1) return Invalid(error, "series_every must be >= 1");
  if (loop_gap < 1) return Invalid(error, "loop_gap must be >= 1");
  BuildingOptions building;  // the generator owns the range of laps
  building.laps = laps;
  if (!building.IsValid(error)) return false;
  if (laps > 1 && !in.empty()) return Invalid(error, "--laps is for the generated building, not --in");
  if (corridors_first && !in.empty())
    return Invalid(error, "--corridors-first is for the generated building, not --in");
  if (out_dir.empty()) return Invalid(error, "out_dir must be given");
  if (variants.empty()) return Invalid(error, "no variant to run");
  for (const std::string& name : variants) {
    if (std::none_of(std::begin(kVariants), std::end(kVariants),
                     [&](const VariantSpec& v) { return name == v.name; }))
      return Invalid(error, "unknown variant (exact, default, sparsified, revisits)");
  }
  return true;
}

LOOPBENCH_JSON_FIELDS(Options, seed, laps, corridors_first, in, truth, out_dir, window,
                      sparsification_distance, settle_steps, join_factor, rotate_joined, rotate_max_leaves,
                      rotate_checks, first_pose_variance, repetitions, exact_relinearizations, series_every,
                      loop_gap, nonlinear_optimum, fit_cost_model, write_maps, frames_dir, frames_every, plan,
                      variants)

json ToJson(const Options& o) {
  json j = o;
  j["storage"] = o.storage == TreemapOptions::Storage::kFloat ? "float" : "double";
  j["frame_size"] = {o.frame_width, o.frame_height};
  return j;
}

std::string Run(const Options& o) {
  const std::filesystem::path dir = experiments::OutputDirectory(o.out_dir);
  Input in = LoadInput(o);
  const std::vector<Step> steps = RobotSteps(in.problem);
  const json provenance = CollectProvenance({in.path, in.seed, o.command_line});
  in.provenance = provenance;

  json building;
  building["input"] = in.name;
  building["counts"] = {{"n_landmarks", in.problem.points.size()},
                        {"m_measurement_rows", 2 * in.problem.observations.size()},
                        {"observations", in.problem.observations.size()},
                        {"p_steps", in.problem.poses.size() - 1},
                        {"poses", in.problem.poses.size()},
                        {"pose_edges", in.problem.edges.size()}};
  building["seed_numbers"] = {
      {"n_landmarks", 725},
      {"m_measurement_rows", 29142},
      {"p_steps", 3297},
      {"k", 16},
      {"source", "the seed's slides (docs/treemap.md §3a), DLR Spatial Cognition data set"}};
  if (!in.world_stats.is_null()) building["world_stats"] = in.world_stats;
  building["dlr_reference"] = DlrReferenceStats();
  building["chi2_input"] = Chi2(in.problem);
  Reference ref;
  if (!in.true_poses.empty()) {
    building["chi2_ground_truth"] = Chi2At(in.problem, in.true_poses, in.true_landmarks);
    std::vector<SE2> dr;
    std::vector<Vector2> dl;
    for (const PoseVertex& p : in.problem.poses) dr.push_back(p.estimate);
    for (const PointVertex& p : in.problem.points) dl.push_back(p.estimate);
    building["input_vs_ground_truth"] = Against(dr, dl, in.true_poses, in.true_landmarks, {});
  }
  if (o.nonlinear_optimum) {
    experiments::Progress("treemap_building", "Ceres' nonlinear optimum from every start");
    Problem2D p = in.problem;
    GroundTruthOptions gt;
    gt.initialisations = GroundTruthOptions::Best();
    const GroundTruthSummary s = SolveGroundTruth(gt, &p);
    building["ceres_optimum"] = ToJson(s);
    ref.has_optimum = true;
    ref.chi2_star = s.best().final_chi2;
    building["chi2_star"] = ref.chi2_star;
    for (const PoseVertex& v : p.poses) ref.optimum_poses.push_back(v.estimate);
    for (const PointVertex& v : p.points) ref.optimum_landmarks.push_back(v.estimate);
    if (!in.true_poses.empty())
      building["ceres_optimum_vs_ground_truth"] =
          Against(ref.optimum_poses, ref.optimum_landmarks, in.true_poses, in.true_landmarks, {});
  }
  if (o.fit_cost_model) {
    experiments::Progress("treemap_building", "timing this machine's QRs for the cost model");
    building["cost_model"] = CostModelJson();
  }

  std::vector<VariantResult> results;
  const VariantResult* def = nullptr;
  for (const VariantSpec& v : kVariants) {
    if (std::find(o.variants.begin(), o.variants.end(), v.name) == o.variants.end()) continue;
    experiments::Progress("treemap_building", std::string("variant ") + v.name);
    results.push_back(RunVariant(v, in, steps, ref, o));
  }
  for (VariantResult& r : results) {
    if (r.record["variant"] == "default") def = &r;
  }
  // What sparsification (and the revisit filter) costs: that map against the default one (same run
  // otherwise).
  for (VariantResult& r : results) {
    if (def == nullptr || !(r.record["variant"] == "sparsified" || r.record["variant"] == "revisits"))
      continue;
    json loss = {{"landmarks_vs_default", ToJson(PointDifference(r.landmarks, def->landmarks))},
                 {"chi2_given_landmarks_increase", r.chi2_given_landmarks - def->chi2_given_landmarks},
                 {"chi2_given_landmarks_relative_increase",
                  (r.chi2_given_landmarks - def->chi2_given_landmarks) / def->chi2_given_landmarks}};
    if (!in.true_landmarks.empty()) {
      loss["landmark_rms_error_vs_truth_increase_m"] = PointDifference(r.landmarks, in.true_landmarks).rms -
                                                       PointDifference(def->landmarks, in.true_landmarks).rms;
    }
    r.record["accuracy"]["loss_vs_default"] = loss;
  }

  // Every map against the converged optimum, in the posterior's metric (building_quality.h).
  if (o.nonlinear_optimum) {
    experiments::Progress("treemap_building", "the maps against the converged optimum");
    building["quality"] = QualityBlock(in, ref, &results);
  } else {
    building["quality"] = {{"skipped", "--no-optimum"}};
  }
  building["options"] = ToJson(o);
  building["provenance"] = provenance;
  experiments::WriteJson(dir / "building.json", building);
  std::vector<json> records;
  for (VariantResult& r : results) {
    r.record["input"] = in.name;
    r.record["counts"] = building["counts"];
    r.record["options"] = ToJson(o);
    r.record["provenance"] = provenance;
    experiments::WriteJson(dir / (r.record["variant"].get<std::string>() + ".json"), r.record);
    records.push_back(r.record);
  }
  const std::string md = SummaryMarkdown(building, records);
  std::ofstream(dir / "summary.md") << md;
  return md;
}

}  // namespace loopbench::treemap_building
