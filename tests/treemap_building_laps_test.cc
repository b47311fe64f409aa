// treemap_building's growth of the worst-case cost (experiments/treemap_building/analysis.h): the
// generated building's tour driven again (--laps, LapGrowthJson), and the fits over the steps before the
// first large loop closes (--loop-gap, FirstLoopClosure, LogGrowthJson).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "treemap_building.h"

namespace loopbench {
namespace {

std::string Temp(const std::string& name) {
  return ::testing::TempDir() + "/treemap_building_laps_test_" + name;
}

// The quick options of these tests: one variant, one run, none of the slow comparisons.
treemap_building::Options Quick(const std::string& variant, const std::string& out) {
  treemap_building::Options o;
  o.variants = {variant};
  o.repetitions = 0;
  o.nonlinear_optimum = false;
  o.fit_cost_model = false;
  o.exact_relinearizations = 0;
  o.out_dir = out;
  return o;
}

bool Valid(const treemap_building::Options& o) { return o.IsValid(nullptr); }

TEST(TreemapBuildingLaps, ReportsEachLapOfTheRepeatedTour) {
  const std::string out = Temp("two_laps");
  std::filesystem::remove_all(out);
  treemap_building::Options o = Quick("sparsified", out);
  o.laps = 2;
  ASSERT_TRUE(Valid(o));
  treemap_building::Run(o);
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
  treemap_building::Options o;
  ASSERT_TRUE(Valid(o));
  o.laps = 0;
  EXPECT_FALSE(Valid(o));
  o.laps = 21;
  EXPECT_FALSE(Valid(o));
  o.laps = 2;
  o.in = "some.g2o";
  EXPECT_FALSE(Valid(o));
  o = {};
  o.loop_gap = 0;
  EXPECT_FALSE(Valid(o));
  o = {};
  o.corridors_first = true;
  o.in = "some.g2o";
  EXPECT_FALSE(Valid(o));
}

// 30 poses along the x axis; landmark 100 is seen from pose 0 and again from pose 25, every other landmark
// from two neighbouring poses only: the first large loop closes at step 25 when --loop-gap is below 25
// (a gap of 25 steps), and there is none from 25 on.
std::string LineWorld() {
  const std::string path = Temp("line.g2o");
  std::ofstream f(path);
  for (int i = 0; i < 30; ++i) f << "VERTEX_SE2 " << i << " " << i << " 0 0\n";
  f << "VERTEX_XY 100 0 1\n";
  for (int j = 1; j < 30; ++j) f << "VERTEX_XY " << 100 + j << " " << j << " -1\n";
  for (int i = 1; i < 30; ++i) f << "EDGE_SE2 " << i - 1 << " " << i << " 1 0 0 100 0 0 100 0 400\n";
  auto observe = [&f](int pose, int landmark, double dx, double dy) {
    f << "EDGE_SE2_XY " << pose << " " << landmark << " " << dx << " " << dy << " 400 0 400\n";
  };
  observe(0, 100, 0, 1);
  observe(25, 100, -25, 1);
  for (int j = 1; j < 30; ++j) {
    observe(j - 1, 100 + j, 1, -1);
    observe(j, 100 + j, 0, -1);
  }
  return path;
}

// Least squares y ~ a + b x: {b, R^2}.
std::pair<double, double> Fit(const std::vector<double>& x, const std::vector<double>& y) {
  const double n = static_cast<double>(x.size());
  double mx = 0, my = 0;
  for (size_t i = 0; i < x.size(); ++i) mx += x[i] / n, my += y[i] / n;
  double sxy = 0, sxx = 0, syy = 0;
  for (size_t i = 0; i < x.size(); ++i)
    sxy += (x[i] - mx) * (y[i] - my), sxx += (x[i] - mx) * (x[i] - mx), syy += (y[i] - my) * (y[i] - my);
  return {sxy / sxx, sxy * sxy / (sxx * syy)};
}

TEST(TreemapBuildingCostGrowth, FitsTheStepsBeforeTheFirstLargeLoop) {
  const std::string world = LineWorld(), out = Temp("line");
  treemap_building::Options o = Quick("default", out);
  o.in = world;
  o.loop_gap = 24;
  std::filesystem::remove_all(out);
  treemap_building::Run(o);
  nlohmann::json r = nlohmann::json::parse(std::ifstream(out + "/default.json"));
  const nlohmann::json& before = r["worst_case_cost_growth"]["before_first_loop"];
  ASSERT_TRUE(before.is_object());
  EXPECT_EQ(before["first_loop_step"], 25);
  EXPECT_EQ(before["steps_fitted"], 15);  // steps 10 .. 24
  // Against the series (every step, costs rounded to 1e-3 us): the values at step 24, and the fits
  // recomputed over steps 10 .. 24 (the rounding moves them by about 1e-4 relative).
  const nlohmann::json& series = r["series"];
  ASSERT_EQ(series["step"][24], 24);
  EXPECT_NEAR(before["worst_us_before_first_loop"].get<double>(), series["worst_case_cost_us"][24], 5e-4);
  EXPECT_EQ(before["k_before_first_loop"], series["largest_node"][24]);
  EXPECT_EQ(before["k_final"], series["largest_node"].back());
  std::vector<double> log_step, step, cost;
  for (int k = 10; k < 25; ++k) {
    log_step.push_back(std::log(static_cast<double>(k)));
    step.push_back(k);
    cost.push_back(series["worst_case_cost_us"][k]);
  }
  const auto [log_b, log_r2] = Fit(log_step, cost);
  const auto [linear_b, linear_r2] = Fit(step, cost);
  EXPECT_NEAR(before["log_fit"]["b_us"].get<double>(), log_b, 1e-3 * std::abs(log_b));
  EXPECT_NEAR(before["log_fit"]["r2"].get<double>(), log_r2, 1e-3);
  EXPECT_NEAR(before["linear_fit_for_contrast"]["b_us_per_step"].get<double>(), linear_b,
              1e-3 * std::abs(linear_b));
  EXPECT_NEAR(before["linear_fit_for_contrast"]["r2"].get<double>(), linear_r2, 1e-3);

  // The half-decade bins' two factors of the cost. The worst path runs through some node at least as
  // costly as the largest one's QR and has height + 1 nodes at most, so 1 <= path <= height + 1 at every
  // step, and so for the medians. The first bin (steps 10 .. 29) recomputed from the series.
  const nlohmann::json& model = r["driver_options"]["cost_model"];
  auto c = [&model](double n) {
    return model["c0"].get<double>() +
           n * (model["c1"].get<double>() + n * (model["c2"].get<double>() + n * model["c3"].get<double>()));
  };
  std::vector<double> path;
  for (int k = 10; k < 30; ++k) {
    path.push_back(1e-6 * series["worst_case_cost_us"][k].get<double>() / c(series["largest_node"][k]));
  }
  std::sort(path.begin(), path.end());
  const nlohmann::json& bins = r["worst_case_cost_growth"]["by_half_decade_of_steps"];
  ASSERT_EQ(bins.size(), 1u);
  EXPECT_EQ(bins[0]["from_step"], 10);
  EXPECT_NEAR(bins[0]["path_in_units_of_c_k_median"].get<double>(), path[10],
              1e-4);  // the upper middle, as Median() takes it
  for (const auto& bin : bins) {
    EXPECT_GE(bin["path_in_units_of_c_k_median"].get<double>(), 1.0);
    EXPECT_LE(bin["path_in_units_of_c_k_median"].get<double>(), bin["height_median"].get<double>() + 1);
  }

  o.loop_gap = 25;  // a gap of exactly 25 steps does not close a loop
  treemap_building::Run(o);
  r = nlohmann::json::parse(std::ifstream(out + "/default.json"));
  EXPECT_TRUE(r["worst_case_cost_growth"]["before_first_loop"].is_null());
}

}  // namespace
}  // namespace loopbench
