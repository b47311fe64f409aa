// loopbench generate small | manhattan | building: a seeded synthetic world, its ground truth and a
// provenance record.

#include <filesystem>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "common.h"
#include "loopbench/io/g2o.h"
#include "loopbench/model/chi2.h"
#include "loopbench/model/input_error.h"
#include "loopbench/report/provenance.h"
#include "loopbench/sim/building.h"
#include "loopbench/sim/manhattan.h"
#include "loopbench/sim/small_world.h"

namespace loopbench::cli {

int RunGenerateSmall(const GenerateSmallCommandOptions& o) {
  SmallWorldOptions options;
  options.poses = o.poses;
  options.landmarks = o.landmarks;
  options.seed = o.seed;
  if (std::string why; !options.IsValid(&why)) throw UsageError(why);

  MakeOutputDirectory(o.out);

  SmallWorld world = GenerateSmallWorld(options);
  const std::string world_path = (std::filesystem::path(o.out) / "world.g2o").string();
  const std::string truth_path = (std::filesystem::path(o.out) / "truth.g2o").string();
  WriteG2oFile(world.problem, world_path);

  Problem2D truth = world.problem;
  for (size_t i = 0; i < truth.poses.size(); ++i) truth.poses[i].estimate = world.true_poses[i];
  for (size_t i = 0; i < truth.points.size(); ++i) truth.points[i].estimate = world.true_points[i];
  WriteG2oFile(truth, truth_path);

  nlohmann::json info;
  info["world"] = "small";
  info["options"] = {{"poses", options.poses},
                     {"landmarks", options.landmarks},
                     {"seed", options.seed},
                     {"closure_radius", options.closure_radius},
                     {"closure_probability", options.closure_probability},
                     {"sigma_xy", options.sigma_xy},
                     {"sigma_theta", options.sigma_theta},
                     {"sigma_point", options.sigma_point}};
  info["poses"] = world.problem.poses.size();
  info["points"] = world.problem.points.size();
  info["pose_edges"] = world.problem.edges.size();
  info["observations"] = world.problem.observations.size();
  info["chi2_dead_reckoning"] = Chi2(world.problem);
  info["chi2_ground_truth"] = Chi2(truth);
  info["files"] = {{"world", "world.g2o"}, {"truth", "truth.g2o"}};
  info["provenance"] = CollectProvenance({"", o.seed, o.command_line});
  WriteText((std::filesystem::path(o.out) / "world.json").string(), info.dump(2) + "\n");
  Progress("loopbench generate small: wrote " + world_path);
  return 0;
}

int RunGenerateManhattan(const GenerateManhattanCommandOptions& o) {
  ManhattanOptions options;
  options.poses = o.poses;
  options.seed = o.seed;
  options.extra_rotation_sigma = o.extra_rotation_sigma;
  options.newer_first = o.newer_first;
  if (std::string why; !options.IsValid(&why)) throw UsageError(why);

  MakeOutputDirectory(o.out);

  const ManhattanWorld world = GenerateManhattan(options);
  const std::string world_path = (std::filesystem::path(o.out) / "world.g2o").string();
  const std::string truth_path = (std::filesystem::path(o.out) / "truth.g2o").string();
  WriteG2oFile(world.problem, world_path);
  Problem2D truth = world.problem;
  for (size_t i = 0; i < truth.poses.size(); ++i) truth.poses[i].estimate = world.true_poses[i];
  WriteG2oFile(truth, truth_path);

  nlohmann::json info;
  info["world"] = "manhattan";
  info["options"] = options.ToJson();
  info["stats"] = world.stats.ToJson();
  info["reference"] = M3500ReferenceStats();
  info["chi2_dead_reckoning"] = Chi2(world.problem);
  info["chi2_ground_truth"] = Chi2(truth);
  info["residuals"] = 3 * world.problem.edges.size();
  info["files"] = {{"world", "world.g2o"}, {"truth", "truth.g2o"}};
  info["provenance"] = CollectProvenance({"", o.seed, o.command_line});
  WriteText((std::filesystem::path(o.out) / "world.json").string(), info.dump(2) + "\n");
  Progress("loopbench generate manhattan: wrote " + world_path);
  return 0;
}

int RunGenerateBuilding(const GenerateBuildingCommandOptions& o) {
  BuildingOptions options;
  options.seed = o.seed;
  options.laps = o.laps;
  if (std::string why; !options.IsValid(&why)) throw UsageError(why);

  MakeOutputDirectory(o.out);

  const BuildingWorld world = GenerateBuilding(options);
  const std::filesystem::path dir(o.out);
  const std::string world_path = (dir / "world.g2o").string();
  WriteG2oFile(world.problem, world_path);
  Problem2D truth = world.problem;
  for (size_t i = 0; i < truth.poses.size(); ++i) truth.poses[i].estimate = world.true_poses[i];
  for (size_t i = 0; i < truth.points.size(); ++i) truth.points[i].estimate = world.true_landmarks[i];
  WriteG2oFile(truth, (dir / "truth.g2o").string());
  WriteText((dir / "plan.json").string(), FloorPlanJson(world.plan).dump() + "\n");

  nlohmann::json info;
  info["world"] = "building";
  info["options"] = options.ToJson();
  info["stats"] = world.stats.ToJson();
  info["reference"] = DlrReferenceStats();
  const Chi2Breakdown chi2_truth = EvaluateChi2(truth);
  info["chi2_dead_reckoning"] = Chi2(world.problem);
  info["chi2_ground_truth"] = chi2_truth.total();
  info["residuals"] = 3 * world.problem.edges.size() + 2 * world.problem.observations.size();
  info["files"] = {{"world", "world.g2o"}, {"truth", "truth.g2o"}, {"plan", "plan.json"}};
  info["provenance"] = CollectProvenance({"", o.seed, o.command_line});
  WriteText((dir / "world.json").string(), info.dump(2) + "\n");
  Progress("loopbench generate building: wrote " + world_path);
  return 0;
}

}  // namespace loopbench::cli
