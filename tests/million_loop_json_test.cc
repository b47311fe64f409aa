// experiments/million_loop's JSON on one story: the block rows as columns of equal length, one row per
// --block steps, and the totals they must agree with.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "check.h"
#include "loopbench/model/chi2.h"
#include "loopbench/model/residuals.h"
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
  // Figure (c): the start story before its final loop against the optimum of the data seen by then, after
  // the run against the whole world's. Holding only the story's landmarks costs no more than holding all.
  const nlohmann::json& story = j["ceres_check"]["start_story"];
  const int steps = j["totals"]["steps"];
  ASSERT_TRUE(story.contains("before") && story.contains("after")) << story.dump();
  EXPECT_GT(story["before"]["steps"].get<int>(), 0);
  EXPECT_LT(story["before"]["steps"].get<int>(), steps);
  EXPECT_EQ(story["before"]["steps"], j["snapshots"]["before"]["step"]);
  EXPECT_TRUE(story["before"]["quality"]["optimum"]["converged"]);
  const double chi2_before = story["before"]["quality"]["optimum"]["chi2_star"];
  EXPECT_LT(chi2_before, q["optimum"]["chi2_star"].get<double>());  // fewer measurements
  for (const char* when : {"before", "after"}) {
    const nlohmann::json& s = story[when]["story"];
    const nlohmann::json& whole =
        std::string(when) == "before" ? story["before"]["quality"]["rows"][0]["landmarks_only"] : treemap;
    EXPECT_TRUE(s["rest_given_story"]["converged"]) << when;
    EXPECT_GE(s["delta_chi2"].get<double>(), -1e-6 * s["chi2_star"].get<double>()) << when;
    EXPECT_LE(s["delta_chi2"].get<double>(), whole["delta_chi2"].get<double>()) << when;
    EXPECT_EQ(s["landmarks"], j["snapshots"][when]["landmarks"]) << when;
    EXPECT_LE(s["aligned_rms_to_optimum_m"].get<double>(), s["rms_to_optimum_m"].get<double>() + 1e-9);
    EXPECT_LE(j["snapshots"][when]["judged_estimate_max_difference_m"].get<double>(), 1e-6) << when;
  }
}

// The data an online estimate had before step t (WorldRecorder::Build(t)): its chi2 at the truth is the sum
// over the first t steps' measurements, evaluated here straight from the streamed steps.
TEST(MillionLoop, PrefixHoldsExactlyTheMeasurementsOfItsSteps) {
  MillionOptions w;
  w.towers = 1;
  w.stories = 1;
  MillionWorld world(w);
  million_loop::WorldRecorder recorder;
  std::vector<MillionStep> steps;
  MillionStep ms;
  while (world.Next(&ms)) {
    recorder.Add(ms);
    steps.push_back(ms);
  }
  const int n = static_cast<int>(steps.size());
  ASSERT_GT(n, 100);
  const Problem2D full = recorder.Build();
  for (int t : {1, 2, n / 3, n - 1, n}) {
    const Problem2D prefix = recorder.Build(t), truth = recorder.Truth(prefix, world);
    double chi2 = 0;
    size_t observations = 0;
    std::set<int> seen;
    for (int k = 0; k < t; ++k) {
      const MillionStep& s = steps[static_cast<size_t>(k)];
      if (k > 0) {
        const Vector3 e =
            PoseEdgeError(steps[static_cast<size_t>(k) - 1].true_pose, s.true_pose, s.odometry());
        chi2 += e.dot(s.odometry_information() * e);
      }
      for (const Observation& o : s.observations) {
        const Vector2 e = ObservationError(s.true_pose, world.TrueLandmark(o.point), o.measurement);
        chi2 += e.dot(o.information * e);
        seen.insert(o.point);
      }
      observations += s.observations.size();
    }
    EXPECT_EQ(prefix.poses.size(), static_cast<size_t>(t));
    EXPECT_EQ(prefix.edges.size(), static_cast<size_t>(t - 1));
    EXPECT_EQ(prefix.observations.size(), observations);
    EXPECT_EQ(prefix.points.size(), seen.size());
    EXPECT_NEAR(Chi2(truth), chi2, 1e-9 * std::max(1.0, chi2)) << "first " << t << " steps";
    for (int i = 0; i < t; i += std::max(1, t / 7)) {  // the same dead reckoning as the whole world's
      EXPECT_EQ(prefix.poses[static_cast<size_t>(i)].estimate.translation(),
                full.poses[static_cast<size_t>(i)].estimate.translation());
    }
  }
  EXPECT_THROW(recorder.Build(n + 1), std::invalid_argument);
}

}  // namespace
}  // namespace loopbench
