// loopbench generate small | manhattan | building: a seeded synthetic world, its ground truth and a
// provenance record.

#include <filesystem>
#include <nlohmann/json.hpp>

#include "generate_common.h"
#include "loopbench/io/g2o.h"
#include "loopbench/model/chi2.h"
#include "loopbench/model/input_error.h"
#include "loopbench/report/json_fields.h"
#include "loopbench/report/provenance.h"

namespace loopbench {

LOOPBENCH_JSON_FIELDS(SmallWorldOptions, poses, landmarks, seed, closure_radius, closure_probability,
                      sigma_xy, sigma_theta, sigma_point)

namespace cli {
namespace {

// Writes DIR/world.g2o (the problem as generated, at dead reckoning) and DIR/truth.g2o (the same graph with
// the true poses, and points, as its estimate); returns the truth.
Problem2D WriteWorld(const std::string& dir, const Problem2D& problem, const std::vector<SE2>& poses,
                     const std::vector<Vector2>& points = {}) {
  WriteG2oFile(problem, (std::filesystem::path(dir) / "world.g2o").string());
  Problem2D truth = problem;
  for (size_t i = 0; i < truth.poses.size(); ++i) truth.poses[i].estimate = poses[i];
  for (size_t i = 0; i < points.size(); ++i) truth.points[i].estimate = points[i];
  WriteG2oFile(truth, (std::filesystem::path(dir) / "truth.g2o").string());
  return truth;
}

}  // namespace

void FinishWorld(nlohmann::json info, const std::string& dir, std::uint64_t seed,
                 const std::string& command_line) {
  const std::filesystem::path path(dir);
  info["provenance"] = CollectProvenance({"", seed, command_line});
  WriteText((path / "world.json").string(), info.dump(2) + "\n");
  Progress("loopbench generate " + info["world"].get<std::string>() + ": wrote " +
           (path / "world.g2o").string());
}

int RunGenerateSmall(const GenerateSmallCommandOptions& o) {
  const SmallWorldOptions& options = o.world;
  StartWorld(options, o.out);
  SmallWorld world = GenerateSmallWorld(options);
  const Problem2D truth = WriteWorld(o.out, world.problem, world.true_poses, world.true_points);

  nlohmann::json info;
  info["world"] = "small";
  info["options"] = options;
  info["poses"] = world.problem.poses.size();
  info["points"] = world.problem.points.size();
  info["pose_edges"] = world.problem.edges.size();
  info["observations"] = world.problem.observations.size();
  info["chi2_dead_reckoning"] = Chi2(world.problem);
  info["chi2_ground_truth"] = Chi2(truth);
  info["files"] = {{"world", "world.g2o"}, {"truth", "truth.g2o"}};
  FinishWorld(info, o.out, options.seed, o.command_line);
  return 0;
}

int RunGenerateManhattan(const GenerateManhattanCommandOptions& o) {
  StartWorld(o.world, o.out);
  const ManhattanWorld world = GenerateManhattan(o.world);
  const Problem2D truth = WriteWorld(o.out, world.problem, world.true_poses);

  nlohmann::json info = WorldInfo("manhattan", o.world, world.stats, M3500ReferenceStats());
  info["chi2_dead_reckoning"] = Chi2(world.problem);
  info["chi2_ground_truth"] = Chi2(truth);
  info["residuals"] = 3 * world.problem.edges.size();
  info["files"] = {{"world", "world.g2o"}, {"truth", "truth.g2o"}};
  FinishWorld(info, o.out, o.world.seed, o.command_line);
  return 0;
}

int RunGenerateBuilding(const GenerateBuildingCommandOptions& o) {
  StartWorld(o.world, o.out);
  const BuildingWorld world = GenerateBuilding(o.world);
  const Problem2D truth = WriteWorld(o.out, world.problem, world.true_poses, world.true_landmarks);
  WriteText((std::filesystem::path(o.out) / "plan.json").string(), FloorPlanJson(world.plan).dump() + "\n");

  nlohmann::json info = WorldInfo("building", o.world, world.stats, DlrReferenceStats());
  info["chi2_dead_reckoning"] = Chi2(world.problem);
  info["chi2_ground_truth"] = EvaluateChi2(truth).total();
  info["residuals"] = 3 * world.problem.edges.size() + 2 * world.problem.observations.size();
  info["files"] = {{"world", "world.g2o"}, {"truth", "truth.g2o"}, {"plan", "plan.json"}};
  FinishWorld(info, o.out, o.world.seed, o.command_line);
  return 0;
}

}  // namespace cli
}  // namespace loopbench
