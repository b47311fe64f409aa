// experiments/million_loop's JSON on one story: the block rows as columns of equal length, one row per
// --block steps, and the totals they must agree with.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "million_loop.h"

namespace loopbench {
namespace {

TEST(MillionLoopJson, WritesOneColumnEntryPerBlock) {
  const std::string out = ::testing::TempDir() + "/million_loop_json_test";
  std::filesystem::remove_all(out);
  million_loop::Options o;
  o.world.towers = 1;
  o.world.stories = 1;
  o.block = 1000;
  o.memory_walk_every = 100000;
  o.out_dir = out;
  million_loop::Run(o);
  const nlohmann::json r = nlohmann::json::parse(std::ifstream(out + "/million_loop.json"));
  const int steps = r["totals"]["steps"];
  const nlohmann::json& blocks = r["blocks"];
  ASSERT_TRUE(blocks.is_object());
  const size_t rows = static_cast<size_t>(steps / 1000);
  ASSERT_GE(rows, 2u);
  for (const auto& [key, column] : blocks.items()) EXPECT_EQ(column.size(), rows) << key;
  for (size_t i = 0; i < rows; ++i) {
    EXPECT_EQ(blocks["step"][i], 1000 * static_cast<int>(i) + 999);
    EXPECT_GE(blocks["max_step_cpu_ms"][i].get<double>(), blocks["mean_step_cpu_ms"][i].get<double>());
    EXPECT_GT(blocks["worst_case_cost_ms"][i].get<double>(), 0.0);
    if (i > 0) {
      EXPECT_GE(blocks["n"][i].get<int>(), blocks["n"][i - 1].get<int>());
    }
  }
  EXPECT_LE(blocks["n"][rows - 1].get<int>(), r["world"]["n"].get<int>());
  // The slowest block maximum is the run's slowest step unless that step fell in the unfinished block.
  double slowest = 0;
  for (const auto& v : blocks["max_step_cpu_ms"]) slowest = std::max(slowest, v.get<double>());
  EXPECT_LE(slowest, r["totals"]["slowest_step_cpu_ms"].get<double>() + 1e-3);
  // Without the Ceres check there is no optimum to judge the map against, and the JSON says so.
  EXPECT_TRUE(r["quality"].contains("skipped"));
  EXPECT_FALSE(r.contains("ceres_check"));
}

// The quick mode (what scripts/run.sh runs): treemap on 1 tower x 3 stories against Ceres on the same
// linearisation and against the nonlinear optimum; Run() reports whether the check passed.
TEST(MillionLoop, QuickMatchesCeres) {
#ifdef LOOPBENCH_SANITIZED
  GTEST_SKIP() << "several minutes under the sanitizers; the Release run covers it";
#endif
  million_loop::Options o;
  o.world.towers = 1;
  o.world.stories = 3;
  o.sparsify = true;
  o.ceres_check = true;
  o.out_dir = ::testing::TempDir() + "/million_loop_quick";
  const million_loop::Result r = million_loop::Run(o);
  EXPECT_TRUE(r.check_passed) << r.summary;
  // The map's quality against the converged optimum, beside dead reckoning's.
  const nlohmann::json j = nlohmann::json::parse(std::ifstream(o.out_dir + "/million_loop.json"));
  const nlohmann::json& q = j["ceres_check"]["quality"];
  ASSERT_TRUE(q.contains("optimum")) << q.dump();
  EXPECT_TRUE(q["optimum"]["converged"]);
  ASSERT_EQ(q["rows"].size(), 2u);
  const nlohmann::json &treemap = q["rows"][0]["landmarks_only"], &dr = q["rows"][1]["landmarks_only"];
  EXPECT_EQ(q["rows"][0]["engine"], "treemap");
  EXPECT_EQ(q["rows"][1]["engine"], "dead_reckoning");
  EXPECT_GE(treemap["delta_chi2"].get<double>(), -1e-6 * q["optimum"]["chi2_star"].get<double>());
  EXPECT_GT(dr["delta_chi2"].get<double>(), 10 * treemap["delta_chi2"].get<double>());
  EXPECT_GT(dr["rms_to_optimum_m"].get<double>(), treemap["rms_to_optimum_m"].get<double>());
  EXPECT_TRUE(q["rows"][0]["full"].is_null());  // the treemap dropped poses: only its landmarks are judged
  EXPECT_TRUE(q["rows"][1]["full"].is_object());
}

}  // namespace
}  // namespace loopbench
