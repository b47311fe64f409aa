// Video frames: the iteration observer, fixed world bounds, FrameWriter's numbering and PNGs, and the
// --frames options of `loopbench solve` and experiments/olson2006, run as a user would.

#include "loopbench/plots/frames.h"

#include <gtest/gtest.h>
#include <png.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "loopbench/io/g2o.h"
#include "loopbench/model/input_error.h"
#include "loopbench/plots/renderer.h"
#include "loopbench/plots/scene.h"
#include "loopbench/sgd/olson.h"
#include "loopbench/sim/manhattan.h"
#include "olson2006.h"
#include "png_read_back.h"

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
  return ::testing::TempDir() + "/frames_test_" + info->test_suite_name() + "_" + info->name() + "_" + name;
}

std::string FreshDir(const std::string& name) {
  const std::string path = Temp(name);
  fs::remove_all(path);
  return path;
}

using Png = loopbench::testing::PngReadBack;
Png ReadPng(const std::string& path) { return loopbench::testing::ReadPngBack(path); }

// The frames in `dir`, in order, checking that their names are frame_00000.png, frame_00001.png, ...
std::vector<Png> Frames(const std::string& dir) {
  std::vector<Png> frames;
  for (int i = 0; fs::exists(dir + "/" + FrameWriter::FrameName(i)); ++i)
    frames.push_back(ReadPng(dir + "/" + FrameWriter::FrameName(i)));
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir)) files += entry.is_regular_file();
  EXPECT_EQ(files, static_cast<int>(frames.size())) << "stray files in " << dir;
  return frames;
}

Problem2D SmallWorld(Problem2D* truth = nullptr) {
  ManhattanOptions m;
  m.poses = 60;
  m.seed = 3;
  ManhattanWorld world = GenerateManhattan(m);
  if (truth) {
    *truth = world.problem;
    for (size_t i = 0; i < truth->poses.size(); ++i) truth->poses[i].estimate = world.true_poses[i];
  }
  return std::move(world.problem);
}

TEST(RunIterations, CallsTheObserverAtTheStartAndAfterEveryIteration) {
  StoppingRule rule;
  rule.max_iterations = 3;
  std::vector<int> seen;
  int at = 0;
  rule.observer = [&](const TracePoint& t) {
    seen.push_back(t.iteration);
    EXPECT_EQ(t.chi2, 10.0 - t.iteration);  // the trace row of the state the engine is in
  };
  const IterativeSummary s = RunIterations(
      "script", rule, [&](int) { ++at; }, [&] { return 10.0 - at; });
  EXPECT_EQ(seen, (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(s.trace.size(), 4u);
}

TEST(DrawMap, FixedContentBoundsOverrideTheScenesOwn) {
  SKIP_WITHOUT_RENDERER();
  // One landmark at (1, 1) in a fixed 0..10 x 0..10 window: 200x200 px with a 0 px margin puts it at
  // column 20, row 180 (20 px per metre, y up), far from the centre where the scene's own bounds would.
  MapScene scene;
  scene.landmarks = {Vector2(1, 1)};
  DrawMapOptions o;
  o.width = o.height = 200;
  o.margin_px = 0;
  o.scale_bar = false;
  o.text = false;
  o.content = Bounds{0, 0, 10, 10};
  const std::unique_ptr<Renderer> renderer = MakeRenderer();
  const Image image = DrawMap(scene, *renderer, o);
  int red = 0, red_in_box = 0;
  for (int y = 0; y < 200; ++y)
    for (int x = 0; x < 200; ++x) {
      const Colour c = image.at(x, y);
      if (c.r > 150 && c.g < 120 && c.b < 120) {
        ++red;
        red_in_box += std::abs(x - 20) <= 3 && std::abs(y - 180) <= 3;
      }
    }
  EXPECT_GE(red, 6);
  EXPECT_EQ(red_in_box, red);
}

TEST(FrameWriter, WritesAFrameEveryNIterationsAndTheLastWithFixedBoundsReplacingOldFrames) {
  SKIP_WITHOUT_RENDERER();
  Problem2D truth;
  Problem2D problem = SmallWorld(&truth);
  FrameOptions o;
  o.dir = FreshDir("frames");
  o.every = 3;
  o.width = 320;
  o.height = 240;
  o.text = {{"git_sha", "abc"}, {"Caption", "small world"}};
  fs::create_directories(o.dir);
  for (int i = 0; i < 6; ++i) std::ofstream(o.dir + "/" + FrameWriter::FrameName(i)) << "an earlier run";
  FrameWriter frames(o, FrameBounds(problem, &truth), &truth);
  SgdOptions sgd;
  sgd.stopping.max_iterations = 7;
  sgd.stopping.observer = [&](const TracePoint& t) { frames.Observe(problem, t); };
  const IterativeSummary s = SolveSgd(sgd, &problem);
  frames.Finish(problem, s.trace.back());
  frames.Finish(problem, s.trace.back());  // twice: still one frame of the last iteration

  EXPECT_EQ(frames.frames(), 4);  // iterations 0, 3, 6 and the last, 7
  const std::vector<Png> written = Frames(o.dir);
  ASSERT_EQ(written.size(), 4u);
  const char* iterations[] = {"0", "3", "6", "7"};
  for (size_t i = 0; i < written.size(); ++i) {
    ASSERT_TRUE(written[i].ok) << i;
    EXPECT_EQ(written[i].width, 320);
    EXPECT_EQ(written[i].height, 240);
    EXPECT_EQ(written[i].text.at("iteration"), iterations[i]);
    EXPECT_EQ(written[i].text.at("frame"), std::to_string(i));
    EXPECT_EQ(written[i].text.at("git_sha"), "abc");
    EXPECT_EQ(written[i].text.at("Caption").rfind("small world; iteration ", 0), 0u);
    EXPECT_EQ(written[i].text.at("WorldBounds"), written[0].text.at("WorldBounds"));  // no jumps
  }
  EXPECT_NEAR(std::stod(written[3].text.at("chi2")), s.final_chi2, 1e-9 * s.final_chi2);
}

TEST(FrameWriter, RejectsOddSizesAndZeroEvery) {
  SKIP_WITHOUT_RENDERER();
  FrameOptions o;
  o.dir = Temp("x");
  std::string why;
  EXPECT_TRUE(o.IsValid(&why));
  o.width = 321;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("even"), std::string::npos);
  o.width = 320;
  o.every = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THROW(FrameWriter(o, Bounds{}), std::invalid_argument);
  o.every = 1;
  std::ofstream(Temp("file")) << "not a directory";
  o.dir = Temp("file") + "/frames";
  EXPECT_THROW(FrameWriter(o, Bounds{}), InputError);
}

// The commands, run as a user would.
int RunCommand(const std::string& command) {
  const int status = std::system((command + " >" + Temp("out") + " 2>" + Temp("err")).c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(FramesCli, SolveWritesTheExpectedFramesForEachIterativeEngine) {
  SKIP_WITHOUT_RENDERER();
  const std::string world = Temp("world.g2o");
  WriteG2oFile(SmallWorld(), world);
  for (const char* engine : {"sgd", "gauss-seidel", "mlr"}) {
    const std::string dir = FreshDir(std::string("frames_") + engine), report = Temp("report.json");
    ASSERT_EQ(RunCommand(std::string(LOOPBENCH_CLI) + " solve --engine " + engine + " --in " + world +
                         " --iterations 5 --every 2 --frames " + dir + " --report " + report),
              0)
        << engine;
    const std::vector<Png> frames = Frames(dir);
    ASSERT_EQ(frames.size(), 4u) << engine;  // iterations 0, 2, 4 and 5
    for (const Png& f : frames) {
      EXPECT_TRUE(f.ok);
      EXPECT_EQ(f.width, 1280);
      EXPECT_EQ(f.height, 720);
      EXPECT_EQ(f.text.at("engine"), engine);
      EXPECT_EQ(f.text.at("input"), world);
      EXPECT_EQ(f.text.at("input_sha256").size(), 64u);
      EXPECT_EQ(f.text.count("command_line"), 1u);
    }
    EXPECT_EQ(frames.back().text.at("iteration"), "5");
    std::ifstream in(report);
    EXPECT_EQ(nlohmann::json::parse(in)["options"]["frames"]["written"], 4);
  }
}

TEST(FramesCli, SolveFrameOptionsAreUsageErrorsWhereTheyDoNotApply) {
  SKIP_WITHOUT_RENDERER();
  const std::string world = Temp("world.g2o");
  WriteG2oFile(SmallWorld(), world);
  const std::string solve = std::string(LOOPBENCH_CLI) + " solve --in " + world;
  EXPECT_EQ(RunCommand(solve + " --engine ceres --frames " + Temp("f")), 2);
  EXPECT_EQ(RunCommand(solve + " --engine sgd --every 2"), 2);  // --every needs --frames
  EXPECT_EQ(RunCommand(solve + " --engine sgd --frames " + Temp("f") + " --every 0"), 2);
  std::ofstream(Temp("file")) << "x";
  EXPECT_EQ(RunCommand(solve + " --engine sgd --iterations 1 --frames " + Temp("file") + "/sub"), 3);
}

TEST(Frames, Olson2006WritesSgdFramesOfTheGeneratedWorld) {
  SKIP_WITHOUT_RENDERER();
  const std::string dir = FreshDir("frames"), out = FreshDir("results");
  olson2006::Options o;
  o.poses = 40;
  o.seconds_per_engine = 0.001;
  o.rotation_noise = {0.1};
  o.poor_sgd_iterations = 5;
  o.frames_dir = dir;
  o.frames_every = 7;
  o.out_dir = out;
  ASSERT_TRUE(o.IsValid(nullptr));
  olson2006::Run(o);
  std::ifstream in(out + "/comparison_manhattan40_seed1.json");
  const nlohmann::json c = nlohmann::json::parse(in);
  const int iterations = c["engines"]["sgd"]["iterations"].get<int>();
  const int expected = iterations / 7 + 1 + (iterations % 7 != 0);
  EXPECT_EQ(c["engines"]["sgd"]["frames"]["written"], expected);
  const std::vector<Png> frames = Frames(dir);
  ASSERT_EQ(static_cast<int>(frames.size()), expected);
  for (const Png& f : frames) EXPECT_TRUE(f.ok);
  EXPECT_EQ(frames.back().text.at("iteration"), std::to_string(iterations));
  EXPECT_EQ(frames[0].text.at("seed"), "1");
}

}  // namespace
}  // namespace loopbench
