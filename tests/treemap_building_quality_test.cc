// treemap_building's map-quality block (experiments/treemap_building/building_quality.h) on the generated
// building, run once without timing repetitions: every map against the converged optimum of the same data,
// beside dead reckoning's, in building.json, in each variant's JSON and in summary.md.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "treemap_building.h"

namespace loopbench {
namespace {

using nlohmann::json;

json Read(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  return json::parse(in);
}

const json& Row(const json& quality, const std::string& name) {
  static const json null;
  for (const json& row : quality["rows"])
    if (row.value("engine", "") == name) return row;
  ADD_FAILURE() << "no quality row for " << name;
  return null;
}

TEST(TreemapBuildingQuality, JudgesEveryMapAgainstTheOptimumBesideDeadReckoning) {
  const std::string out = ::testing::TempDir() + "/treemap_building_quality_test";
  std::filesystem::remove_all(out);
  treemap_building::Options o;
  o.variants = {"exact", "default"};
  o.repetitions = 0;
  o.fit_cost_model = false;
  o.exact_relinearizations = 1;
  o.out_dir = out;
  ASSERT_TRUE(o.IsValid(nullptr));
  const std::string summary = treemap_building::Run(o);

  const json building = Read(out + "/building.json");
  const json& q = building["quality"];
  ASSERT_TRUE(q.contains("optimum")) << q.dump();
  const double chi2_star = q["optimum"]["chi2_star"];
  EXPECT_TRUE(q["optimum"]["converged"]);
  // Converged from the lowest start, so no higher than Ceres' best batch solve.
  EXPECT_LE(chi2_star, building["chi2_star"].get<double>() * (1 + 1e-9));
  const double tolerance = 1e-6 * chi2_star;

  const json& dr = Row(q, "dead_reckoning");
  const json& exact = Row(q, "exact");
  const json& passes = Row(q, "exact_after_relinearization_passes");
  EXPECT_NEAR(Row(q, "ceres_best_start")["full"]["delta_chi2"].get<double>(), 0.0, 1e-3 * chi2_star);
  // The excess over the optimum: dead reckoning is far above the treemap's maps, in both measures.
  for (const char* name : {"exact", "default"}) {
    const json& map = Row(q, name)["landmarks_only"];
    EXPECT_GE(map["delta_chi2"].get<double>(), -tolerance) << name;
    EXPECT_GT(dr["landmarks_only"]["delta_chi2"].get<double>(), 100 * map["delta_chi2"].get<double>())
        << name;
    EXPECT_GT(dr["landmarks_only"]["rms_to_optimum_m"].get<double>(), map["rms_to_optimum_m"].get<double>());
    EXPECT_EQ(map["dof"], 2 * building["counts"]["n_landmarks"].get<int>() - 3);
  }
  ASSERT_TRUE(exact["full"].is_object());
  EXPECT_TRUE(Row(q, "default")["full"].is_null());  // it dropped poses: only its landmarks are judged
  EXPECT_GT(dr["full"]["delta_chi2_per_dof"].get<double>(),
            100 * exact["full"]["delta_chi2_per_dof"].get<double>());
  EXPECT_FALSE(dr["full"]["rms_to_truth_m"].is_null());
  // A Gauss-Newton pass over every leaf moves the exact map towards the optimum.
  EXPECT_LT(passes["full"]["delta_chi2"].get<double>(), exact["full"]["delta_chi2"].get<double>());

  // Each variant's JSON carries its own rows beside dead reckoning's; its landmarks-only chi2 is the
  // minimum over the poses that the accuracy block found from another start.
  for (const char* name : {"exact", "default"}) {
    const json r = Read(out + "/" + name + ".json");
    ASSERT_TRUE(r.contains("quality")) << name;
    EXPECT_EQ(r["quality"]["map"]["engine"], name);
    EXPECT_EQ(r["quality"]["dead_reckoning"], dr);
    EXPECT_NEAR(r["quality"]["map"]["landmarks_only"]["chi2"].get<double>(),
                r["accuracy"]["chi2_given_landmarks"].get<double>(), 1e-3 * chi2_star)
        << name;
  }
  EXPECT_TRUE(Read(out + "/default.json")["quality"]["after_relinearization_passes"].is_null());
  EXPECT_NE(summary.find("Map quality against the converged optimum"), std::string::npos);
  EXPECT_NE(summary.find("| dead_reckoning |"), std::string::npos);
}

TEST(TreemapBuildingQuality, SaysWhyWithoutTheOptimum) {
  const std::string out = ::testing::TempDir() + "/treemap_building_quality_test_none";
  std::filesystem::remove_all(out);
  treemap_building::Options o;
  o.variants = {"sparsified"};
  o.repetitions = 0;
  o.fit_cost_model = false;
  o.nonlinear_optimum = false;
  o.out_dir = out;
  const std::string summary = treemap_building::Run(o);
  EXPECT_EQ(Read(out + "/building.json")["quality"]["skipped"], "--no-optimum");
  EXPECT_EQ(summary.find("Map quality against"), std::string::npos);
}

}  // namespace
}  // namespace loopbench
