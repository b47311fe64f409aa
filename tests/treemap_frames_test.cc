// Video frames of growing maps: GrowingMapFrameWriter on a hand-made snapshot (no engine), treemap's step
// observer (never changes the result), TreemapFrameWriter's count, scene and pixels, and `solve --engine
// treemap --frames` / `treemap_building --frames` run as a user would.

#include <gtest/gtest.h>
#include <png.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>

#include "loopbench/experiments/map_snapshot.h"
#include "loopbench/io/g2o.h"
#include "loopbench/model/problem2d_builder.h"
#include "loopbench/plots/growing_map_frames.h"
#include "loopbench/plots/renderer.h"
#include "loopbench/sim/small_world.h"
#include "loopbench/treemap/solve.h"
#include "png_read_back.h"
#include "treemap_building.h"

namespace loopbench {
namespace {

namespace fs = std::filesystem;

// One llvmpipe thread per test process: ctest runs the cases side by side on 2 cores.
const bool kOneThread = (setenv("LP_NUM_THREADS", "1", 0), true);

// Drawing needs the renderer; a build configured with -DLOOPBENCH_WITH_OSMESA=OFF has none and skips.
#define SKIP_WITHOUT_RENDERER() \
  if (!HaveRenderer()) GTEST_SKIP() << "built without OSMesa (-DLOOPBENCH_WITH_OSMESA=OFF)"

std::string Temp(const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return ::testing::TempDir() + "/treemap_frames_test_" + info->test_suite_name() + "_" + info->name() + "_" +
         name;
}

std::string FreshDir(const std::string& name) {
  const std::string path = Temp(name);
  fs::remove_all(path);
  return path;
}

struct Png : loopbench::testing::PngReadBack {
  std::vector<Colour> pixels;  // rows top to bottom
};

Png ReadPng(const std::string& path) {
  Png r;
  static_cast<loopbench::testing::PngReadBack&>(r) = loopbench::testing::ReadPngBack(path);
  for (size_t i = 0; i + 3 < r.rgba.size(); i += 4)
    r.pixels.push_back({r.rgba[i], r.rgba[i + 1], r.rgba[i + 2], 255});
  return r;
}

int CountNear(const Png& png, Colour c, int tolerance = 40) {
  int n = 0;
  for (const Colour& p : png.pixels)
    n += std::abs(p.r - c.r) + std::abs(p.g - c.g) + std::abs(p.b - c.b) <= tolerance;
  return n;
}

// Trajectory and its odometry halo: the path drawn so far.
int PathPixels(const Png& png) {
  return CountNear(png, palette::kTrajectory) + CountNear(png, palette::kOdometry);
}

std::vector<Png> Frames(const std::string& dir) {
  std::vector<Png> frames;
  for (int i = 0; fs::exists(dir + "/" + FrameWriter::FrameName(i)); ++i)
    frames.push_back(ReadPng(dir + "/" + FrameWriter::FrameName(i)));
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir)) files += entry.is_regular_file();
  EXPECT_EQ(files, static_cast<int>(frames.size())) << "stray files in " << dir;
  return frames;
}

// Landmarks and loop closures, 47 poses: 47 is prime, so no `every` below divides the step count.
SmallWorld World() {
  SmallWorldOptions o;
  o.poses = 47;
  o.landmarks = 15;
  o.seed = 4;
  return GenerateSmallWorld(o);
}

Problem2D Truth(const SmallWorld& world) {
  Problem2D truth = world.problem;
  for (size_t i = 0; i < truth.poses.size(); ++i) truth.poses[i].estimate = world.true_poses[i];
  for (size_t j = 0; j < truth.points.size(); ++j) truth.points[j].estimate = world.true_points[j];
  return truth;
}

bool SameBits(const Problem2D& a, const Problem2D& b) {
  if (a.poses.size() != b.poses.size() || a.points.size() != b.points.size()) return false;
  for (size_t i = 0; i < a.poses.size(); ++i) {
    const double x[3] = {a.poses[i].estimate.x(), a.poses[i].estimate.y(), a.poses[i].estimate.theta()};
    const double y[3] = {b.poses[i].estimate.x(), b.poses[i].estimate.y(), b.poses[i].estimate.theta()};
    if (std::memcmp(x, y, sizeof x) != 0) return false;
  }
  for (size_t j = 0; j < a.points.size(); ++j)
    if (std::memcmp(a.points[j].estimate.data(), b.points[j].estimate.data(), 2 * sizeof(double)) != 0)
      return false;
  return true;
}

// Three poses in a row and one landmark: the input a hand-made snapshot indexes into.
Problem2D ThreePoses() {
  Problem2DBuilder b("three.g2o");
  for (int i = 0; i < 3; ++i) b.AddPose(i, SE2(2.0 * i, 0, 0), i + 1);
  b.AddPoint(10, Vector2(2, 2), 4);
  b.AddEdge(0, 1, SE2(2, 0, 0), Matrix3::Identity(), 5);
  b.AddEdge(1, 2, SE2(2, 0, 0), Matrix3::Identity(), 6);
  b.AddEdge(2, 0, SE2(-4, 0, 0), Matrix3::Identity(), 7);
  b.AddObservation(1, 10, Vector2(0, 2), Matrix2::Identity(), 8);
  return std::move(b).Build();
}

TEST(GrowingMapFrameWriter, DrawsAHandMadeSnapshotWithoutAnEngine) {
  SKIP_WITHOUT_RENDERER();
  const Problem2D problem = ThreePoses();
  Problem2D truth = problem;
  truth.points[0].estimate = Vector2(2, 3);
  FrameOptions f;
  f.dir = FreshDir("frames");
  f.every = 2;
  f.width = f.height = 128;
  GrowingMapFrameWriter writer(f, problem, &truth);
  EXPECT_FALSE(writer.Due(1));
  EXPECT_TRUE(writer.Due(2));
  EXPECT_TRUE(writer.Due(3));  // the last step

  MapSnapshot s;
  s.steps = 2;
  s.poses = {{0, SE2(0, 0, 0)}, {1, SE2(2, 0.5, 0)}};
  s.edges = {{0, 1, true}};
  s.landmarks = {{0, Vector2(2, 2.5)}};
  s.current_rays = {Vector2(2, 2.5)};
  s.step_seconds = 0.002;
  s.text = {{"leaves", "2"}};
  const MapScene scene = writer.Scene(s);
  EXPECT_EQ(scene.trajectory, (std::vector<Vector2>{Vector2(0, 0), Vector2(2, 0.5)}));
  ASSERT_EQ(scene.odometry_edges.size(), 1u);
  EXPECT_EQ(scene.odometry_edges[0].b, Vector2(2, 0.5));
  EXPECT_TRUE(scene.loop_closures.empty());
  EXPECT_EQ(scene.truth_trajectory.size(), 2u);  // only the poses seen so far
  EXPECT_EQ(scene.landmarks_truth, std::vector<Vector2>{Vector2(2, 3)});
  EXPECT_NE(scene.caption.find("step 2 of 3, 1 landmarks"), std::string::npos) << scene.caption;

  writer.Write(s);
  s.landmarks[0].estimate = Vector2::Constant(std::nan(""));  // not estimated yet: only its truth is drawn
  s.steps = 3;
  s.poses.push_back({2, SE2(4, 0, 0)});
  s.edges.push_back({1, 2, true});
  s.edges.push_back({2, 0, false});
  EXPECT_TRUE(writer.Scene(s).landmarks.empty());
  EXPECT_EQ(writer.Scene(s).loop_closures.size(), 1u);
  writer.Write(s);
  EXPECT_EQ(writer.frames(), 2);
  const std::vector<Png> written = Frames(f.dir);
  ASSERT_EQ(written.size(), 2u);
  EXPECT_EQ(written[0].text.at("leaves"), "2");
  EXPECT_EQ(written[0].text.at("pose_index"), "1");
  EXPECT_EQ(written[1].text.at("step"), "3");
  EXPECT_NE(written[0].text.at("Caption").find("step time 2.000 ms"), std::string::npos);
  for (const Png& png : written) EXPECT_GE(CountNear(png, palette::kCurrentPose), 20);

  MapSnapshot bad = s;
  bad.edges.push_back({0, 3, true});  // no fourth pose in the snapshot
  EXPECT_THROW(writer.Write(bad), std::invalid_argument);
  bad = s;
  bad.poses[0].index = 3;  // no fourth pose in the problem
  EXPECT_THROW(writer.Write(bad), std::invalid_argument);
  EXPECT_THROW(writer.Write(MapSnapshot{}), std::invalid_argument);
}

TEST(TreemapFrameWriter, WritesCeilStepsOverEveryFramesOfAGrowingPathWithoutChangingTheResult) {
  SKIP_WITHOUT_RENDERER();
  const SmallWorld world = World();
  const Problem2D truth = Truth(world);
  const int steps = static_cast<int>(world.problem.poses.size());
  FrameOptions f;
  f.dir = FreshDir("frames");
  f.every = 10;
  f.width = 256;
  f.height = 192;
  f.text = {{"git_sha", "abc"}};
  fs::create_directories(f.dir);
  for (int i = 0; i < 9; ++i) std::ofstream(f.dir + "/" + FrameWriter::FrameName(i)) << "an earlier run";
  TreemapFrameWriter frames(f, world.problem, &truth);

  Problem2D with = world.problem, without = world.problem;
  TreemapSolveOptions options;
  std::vector<size_t> trajectory_sizes, landmark_counts;
  options.step_observer = [&](const Slam2DDriver& driver, const Slam2DStepRecord& record) {
    frames.Observe(driver, record);
    const MapScene scene = frames.Scene(driver);
    trajectory_sizes.push_back(scene.trajectory.size());
    landmark_counts.push_back(scene.landmarks.size());
    // The frame shows the step's own estimate: the newest pose where the driver has it.
    const Vector2 newest = driver.PoseEstimate(record.pose).translation();
    EXPECT_EQ(scene.trajectory.back(), newest);
  };
  const TreemapSummary s_with = SolveTreemap(options, &with);
  options.step_observer = nullptr;
  const TreemapSummary s_without = SolveTreemap(options, &without);
  EXPECT_TRUE(SameBits(with, without));  // frames never change the result
  EXPECT_EQ(s_with.final_chi2, s_without.final_chi2);

  ASSERT_EQ(static_cast<int>(trajectory_sizes.size()), steps);
  for (int k = 0; k < steps; ++k)
    EXPECT_EQ(trajectory_sizes[static_cast<size_t>(k)], static_cast<size_t>(k + 1));
  EXPECT_EQ(landmark_counts.back(), world.problem.points.size());
  EXPECT_LE(landmark_counts.front(), landmark_counts.back());

  const int expected = (steps + f.every - 1) / f.every;  // steps 10, 20, 30, 40 and the last, 47
  EXPECT_EQ(frames.frames(), expected);
  const std::vector<Png> written = Frames(f.dir);
  ASSERT_EQ(static_cast<int>(written.size()), expected);
  const char* step_names[] = {"10", "20", "30", "40", "47"};
  int previous_path = 0;
  for (size_t i = 0; i < written.size(); ++i) {
    const Png& png = written[i];
    ASSERT_TRUE(png.ok) << i;
    EXPECT_EQ(png.width, 256);
    EXPECT_EQ(png.height, 192);
    EXPECT_EQ(png.text.at("step"), step_names[i]);
    EXPECT_EQ(png.text.at("steps"), std::to_string(steps));
    EXPECT_EQ(png.text.at("frame"), std::to_string(i));
    EXPECT_EQ(png.text.at("git_sha"), "abc");
    EXPECT_EQ(png.text.at("WorldBounds"), written[0].text.at("WorldBounds"));  // no jumps
    EXPECT_NE(png.text.at("Caption").find("step " + std::string(step_names[i]) + " of 47"),
              std::string::npos);
    EXPECT_NE(png.text.at("Caption").find(" ms"), std::string::npos);  // the step time
    // The path grows: more path-coloured pixels in every frame; the current pose is highlighted.
    const int path = PathPixels(png);
    EXPECT_GT(path, previous_path) << "frame " << i;
    previous_path = path;
    EXPECT_GE(CountNear(png, palette::kCurrentPose), 20) << "frame " << i;
    EXPECT_GT(CountNear(png, palette::kLandmark), 0) << "frame " << i;
  }
  EXPECT_EQ(written.back().text.at("landmarks"), std::to_string(world.problem.points.size()));
}

TEST(TreemapFrameWriter, DrawsTheFloorPlanAndRejectsAStepTwice) {
  SKIP_WITHOUT_RENDERER();
  const SmallWorld world = World();
  FloorPlan plan;
  plan.walls = {{Vector2(-5, -5), Vector2(5, -5)}, {Vector2(5, -5), Vector2(5, 5)}};
  FrameOptions f;
  f.dir = FreshDir("frames");
  f.every = 1000;  // only the last step's frame
  f.width = f.height = 128;
  TreemapFrameWriter frames(f, world.problem, nullptr, &plan);
  EXPECT_LE(frames.world().min_x, -5.0);  // the plan is inside the fixed bounds
  TreemapSolveOptions options;
  bool twice_rejected = false;
  options.step_observer = [&](const Slam2DDriver& driver, const Slam2DStepRecord& record) {
    frames.Observe(driver, record);
    if (record.step == 0) {
      try {
        frames.Observe(driver, record);
      } catch (const std::invalid_argument&) {
        twice_rejected = true;
      }
    }
  };
  Problem2D problem = world.problem;
  SolveTreemap(options, &problem);
  EXPECT_TRUE(twice_rejected);
  const std::vector<Png> written = Frames(f.dir);
  ASSERT_EQ(written.size(), 1u);
  EXPECT_GT(CountNear(written[0], palette::kWall), 20);
}

// The commands, run as a user would.
int RunCommand(const std::string& command) {
  const int status = std::system((command + " >" + Temp("out") + " 2>" + Temp("err")).c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(TreemapFramesCli, SolveWritesFramesAndTheSameMapAsWithout) {
  SKIP_WITHOUT_RENDERER();
  const SmallWorld world = World();
  const std::string in = Temp("world.g2o"), truth = Temp("truth.g2o"), plan = Temp("plan.json");
  WriteG2oFile(world.problem, in);
  WriteG2oFile(Truth(world), truth);
  std::ofstream(plan) << R"({"walls": [[-5, -5, 5, -5]]})";
  const std::string dir = FreshDir("frames"), report = Temp("report.json");
  const std::string solve = std::string(LOOPBENCH_CLI) + " solve --engine treemap --in " + in;
  ASSERT_EQ(RunCommand(solve + " --out " + Temp("plain.g2o")), 0);
  ASSERT_EQ(RunCommand(solve + " --out " + Temp("framed.g2o") + " --frames " + dir + " --every 5 --truth " +
                       truth + " --plan " + plan + " --report " + report),
            0)
      << ReadText(Temp("err"));
  EXPECT_EQ(ReadText(Temp("plain.g2o")), ReadText(Temp("framed.g2o")));  // bit for bit

  const std::vector<Png> frames = Frames(dir);
  ASSERT_EQ(frames.size(), 10u);  // ceil(47 / 5): steps 5, 10, ..., 45 and 47
  for (const Png& f : frames) {
    EXPECT_TRUE(f.ok);
    EXPECT_EQ(f.width, 1280);
    EXPECT_EQ(f.height, 720);
    EXPECT_EQ(f.text.at("engine"), "treemap");
    EXPECT_EQ(f.text.at("input"), in);
    EXPECT_EQ(f.text.at("truth"), truth);
    EXPECT_EQ(f.text.at("input_sha256").size(), 64u);
    EXPECT_GT(CountNear(f, palette::kTruthTrajectory), 0);
    EXPECT_GT(CountNear(f, palette::kWall), 0);
  }
  EXPECT_EQ(frames.back().text.at("step"), "47");
  std::ifstream r(report);
  const nlohmann::json j = nlohmann::json::parse(r);
  EXPECT_EQ(j["options"]["frames"]["written"], 10);
  EXPECT_EQ(j["options"]["frames"]["every"], 5);
}

TEST(TreemapFramesCli, FrameOptionsAreUsageErrorsWhereTheyDoNotApply) {
  SKIP_WITHOUT_RENDERER();
  const std::string in = Temp("world.g2o");
  WriteG2oFile(World().problem, in);
  const std::string solve = std::string(LOOPBENCH_CLI) + " solve --in " + in;
  EXPECT_EQ(RunCommand(solve + " --engine treemap --truth " + in), 2);  // --truth needs --frames
  EXPECT_EQ(RunCommand(solve + " --engine treemap --every 3"), 2);
  EXPECT_EQ(RunCommand(solve + " --engine sgd --frames " + Temp("f") + " --plan " + Temp("p.json")), 2);
  EXPECT_EQ(RunCommand(solve + " --engine treemap --frames " + Temp("f") + " --plan " + Temp("missing.json")),
            3);
}

TEST(TreemapFrames, TreemapBuildingWritesFramesPerVariant) {
  SKIP_WITHOUT_RENDERER();
  const SmallWorld world = World();
  const std::string in = Temp("world.g2o"), truth = Temp("truth.g2o");
  WriteG2oFile(world.problem, in);
  WriteG2oFile(Truth(world), truth);
  const std::string frames = FreshDir("frames"), out = FreshDir("results");
  treemap_building::Options o;
  o.in = in;
  o.truth = truth;
  o.variants = {"exact"};
  o.repetitions = 0;
  o.nonlinear_optimum = false;
  o.fit_cost_model = false;
  o.exact_relinearizations = 0;
  o.out_dir = out;
  o.frames_dir = frames;
  o.frames_every = 20;
  o.frame_width = 128;
  o.frame_height = 96;
  ASSERT_TRUE(o.IsValid(nullptr));
  treemap_building::Run(o);
  const std::vector<Png> written = Frames(frames + "/exact");
  ASSERT_EQ(written.size(), 3u);  // steps 20, 40, 47
  for (const Png& f : written) {
    EXPECT_TRUE(f.ok);
    EXPECT_EQ(f.width, 128);
    EXPECT_EQ(f.height, 96);
    EXPECT_EQ(f.text.at("variant"), "exact");
  }
  std::ifstream r(out + "/exact.json");
  EXPECT_EQ(nlohmann::json::parse(r)["frames"]["written"], 3);
}

// The command line's own rule (experiments/treemap_building/main.cc), so a subprocess.
TEST(TreemapFramesCli, TreemapBuildingEveryNeedsFrames) {
  EXPECT_EQ(RunCommand(std::string(LOOPBENCH_TREEMAP_BUILDING) + " --every 3"), 2);
}

}  // namespace
}  // namespace loopbench
