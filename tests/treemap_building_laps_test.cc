// treemap_building --laps: the generated building's tour driven again, and the per-lap growth of the
// worst-case cost it reports (experiments/treemap_building/analysis.h, LapGrowthJson).

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

namespace loopbench {
namespace {

std::string Temp(const std::string& name) {
  return ::testing::TempDir() + "/treemap_building_laps_test_" + name;
}

int RunExperiment(const std::string& arguments) {
  const std::string command =
      std::string(LOOPBENCH_TREEMAP_BUILDING) + " " + arguments + " >" + Temp("out") + " 2>" + Temp("err");
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(TreemapBuildingLaps, ReportsEachLapOfTheRepeatedTour) {
  const std::string out = Temp("two_laps");
  std::filesystem::remove_all(out);
  ASSERT_EQ(RunExperiment(
                "--laps 2 --variants sparsified --repetitions 0 --no-optimum --no-cost-fit --relinearize 0 "
                "--out " +
                out),
            0);
  std::ifstream in(out + "/sparsified.json");
  ASSERT_TRUE(in.good());
  const nlohmann::json r = nlohmann::json::parse(in);
  EXPECT_EQ(r["options"]["laps"], 2);
  const int steps = r["counts"]["p_steps"];
  ASSERT_EQ(steps % 2, 0);
  const nlohmann::json& laps = r["worst_case_cost_by_lap"]["laps"];
  ASSERT_EQ(laps.size(), 2u);
  EXPECT_EQ(laps[0]["from_step"], 1);
  EXPECT_EQ(laps[0]["to_step"], steps / 2);
  EXPECT_EQ(laps[1]["from_step"], steps / 2 + 1);
  EXPECT_EQ(laps[1]["to_step"], steps);
  EXPECT_EQ(laps[1]["leaves_at_end"], r["tree"]["final"]["leaves"]);
  for (const auto& lap : laps) {
    EXPECT_GT(lap["worst_median_us"].get<double>(), 0.0);
    EXPECT_GE(lap["worst_max_us"].get<double>(), lap["worst_median_us"].get<double>());
  }
  // The last step's cost is the tree's reported one, and lies within the last lap's range.
  const double final_us = 1e6 * r["tree"]["final"]["worst_case_cost"].get<double>();
  EXPECT_LE(final_us, laps[1]["worst_max_us"].get<double>() + 1e-6);
  EXPECT_GT(r["worst_case_cost_by_lap"]["after_first_lap"]["log_ratio_for_reference"].get<double>(), 1.0);
}

TEST(TreemapBuildingLaps, RejectsBadLaps) {
  EXPECT_EQ(RunExperiment("--laps 0"), 2);
  EXPECT_EQ(RunExperiment("--laps 21"), 2);
  EXPECT_EQ(RunExperiment("--laps 2 --in some.g2o"), 2);
}

}  // namespace
}  // namespace loopbench
