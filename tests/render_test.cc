// Map rendering: pixel statistics of a known scene (colours inside the boxes where they belong and nowhere
// else), orientation, determinism, PNG round trip with text chunks, floor-plan errors, and the render and
// video commands' exit codes.

#include <gtest/gtest.h>
#include <png.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>

#include "loopbench/model/input_error.h"
#include "loopbench/model/problem2d_builder.h"
#include "loopbench/plots/floor_plan.h"
#include "loopbench/plots/osmesa_renderer.h"
#include "loopbench/plots/png.h"
#include "loopbench/plots/renderer.h"
#include "loopbench/plots/scene.h"
#include "loopbench/plots/text.h"
#include "png_read_back.h"

namespace loopbench {
namespace {

// One llvmpipe thread per test process: ctest runs the cases side by side on 2 cores.
const bool kOneThread = (setenv("LP_NUM_THREADS", "1", 0), true);

// Drawing needs the renderer; a build configured with -DLOOPBENCH_WITH_OSMESA=OFF has none and skips.
#define SKIP_WITHOUT_RENDERER() \
  if (!HaveRenderer()) GTEST_SKIP() << "built without OSMesa (-DLOOPBENCH_WITH_OSMESA=OFF)"

// A path unique to the running test; directories are made fresh.
std::string Temp(const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return ::testing::TempDir() + "/render_test_" + info->test_suite_name() + "_" + info->name() + "_" + name;
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string FreshDir(const std::string& name) {
  const std::string path = Temp(name);
  std::filesystem::remove_all(path);
  std::filesystem::create_directories(path);
  return path;
}

// The known scene, 20 m x 10 m: a wall rectangle around it, a path along y = 2, two landmark estimates high
// up (y = 8), one true landmark in the middle and a vertical loop closure at x = 3. At 440x240 with a 20 px
// margin that is exactly 0.05 m per pixel, world x -1..21 and y -1..11.
MapScene KnownScene() {
  MapScene s;
  const Vector2 a(0, 0), b(20, 0), c(20, 10), d(0, 10);
  s.walls = {{a, b}, {b, c}, {c, d}, {d, a}};
  for (int i = 0; i <= 16; ++i) s.trajectory.push_back(Vector2(2 + i, 2));
  s.landmarks = {Vector2(5, 8), Vector2(15, 8)};
  s.landmarks_truth = {Vector2(10, 5)};
  s.loop_closures = {{Vector2(3, 6), Vector2(3, 9)}};
  return s;
}

DrawMapOptions KnownOptions() {
  DrawMapOptions o;
  o.width = 440;
  o.height = 240;
  o.margin_px = 20;
  o.text = false;  // the geometry alone; text has its own tests
  return o;
}

struct Box {
  int x0, y0, x1, y1;  // inclusive pixel columns / rows
  bool Contains(int x, int y) const { return x >= x0 && x <= x1 && y >= y0 && y <= y1; }
};

// Antialiased edges blend a colour with the white background. A pixel counts as `colour` when it is such a
// blend with at least 45% coverage; grey and black, which blend along the same axis, count only when pure.
bool Near(Colour p, Colour c) {
  if (c.r == c.g && c.g == c.b)
    return std::abs(p.r - c.r) <= 40 && std::abs(p.g - c.g) <= 40 && std::abs(p.b - c.b) <= 40;
  const double d[3] = {c.r - 255.0, c.g - 255.0, c.b - 255.0}, q[3] = {p.r - 255.0, p.g - 255.0, p.b - 255.0};
  const double t = (q[0] * d[0] + q[1] * d[1] + q[2] * d[2]) / (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  double residual = 0;
  for (int i = 0; i < 3; ++i) residual += (q[i] - t * d[i]) * (q[i] - t * d[i]);
  return t >= 0.45 && residual <= 16 * 16;
}

// Pixels of `colour` inside any of `boxes` and outside all of them.
struct Count {
  int inside = 0, outside = 0;
  double mean_row = 0;
};
Count CountColour(const Image& image, Colour colour, const std::vector<Box>& boxes) {
  Count n;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      if (!Near(image.at(x, y), colour)) continue;
      bool in = false;
      for (const Box& b : boxes) in = in || b.Contains(x, y);
      (in ? n.inside : n.outside)++;
      n.mean_row += y;
    }
  if (n.inside + n.outside > 0) n.mean_row /= n.inside + n.outside;
  return n;
}

TEST(OsmesaRenderer, DrawsEachElementWhereItBelongsInItsColour) {
  SKIP_WITHOUT_RENDERER();
  OsmesaRenderer renderer;
  MapLegend legend;
  const Image image = DrawMap(KnownScene(), renderer, KnownOptions(), &legend);
  ASSERT_EQ(image.width, 440);
  ASSERT_EQ(image.height, 240);
  ASSERT_EQ(image.rgba.size(), 440u * 240 * 4);
  EXPECT_NEAR(legend.metres_per_pixel, 0.05, 1e-12);
  EXPECT_NEAR(legend.world.min_x, -1, 1e-12);
  EXPECT_NEAR(legend.world.max_y, 11, 1e-12);
  EXPECT_EQ(image.at(220, 100), palette::kBackground);  // empty floor

  // Walls: 3 px lines along the rectangle (0,0)-(20,0)-(20,10)-(0,10): rows 20 and 220, columns 20 and 420.
  const Count walls =
      CountColour(image, palette::kWall,
                  {{16, 16, 424, 24}, {16, 216, 424, 224}, {16, 16, 24, 224}, {416, 16, 424, 224}});
  EXPECT_GE(walls.inside, 2 * 2 * (400 + 200));  // at least 2 of the 3 px across
  EXPECT_EQ(walls.outside, 0);

  // The path, y = 2 (row 180) from x = 2 to 18 (columns 60..380), 1.5 px wide.
  const Count path = CountColour(image, palette::kTrajectory, {{56, 176, 384, 184}});
  EXPECT_GT(path.inside, 300);
  EXPECT_EQ(path.outside, 0);

  // Landmark estimates: 4 px dots at (5, 8) and (15, 8) -> (120, 60) and (320, 60).
  const Box left{115, 55, 125, 65}, right{315, 55, 325, 65};
  EXPECT_GE(CountColour(image, palette::kLandmark, {left}).inside, 6);
  EXPECT_GE(CountColour(image, palette::kLandmark, {right}).inside, 6);
  EXPECT_EQ(CountColour(image, palette::kLandmark, {left, right}).outside, 0);

  // Ground truth: a 5 px dot at (10, 5) -> (220, 120).
  const Count green = CountColour(image, palette::kLandmarkTruth, {{215, 115, 225, 125}});
  EXPECT_GE(green.inside, 9);
  EXPECT_EQ(green.outside, 0);

  // The loop closure: x = 3 (column 80), y = 6..9 (rows 40..100).
  const Count orange = CountColour(image, palette::kLoopClosure, {{76, 36, 84, 104}});
  EXPECT_GT(orange.inside, 40);
  EXPECT_EQ(orange.outside, 0);

  // Scale bar: 2 m (40 px, a round fifth of 22 m) in the bottom-left margin.
  EXPECT_DOUBLE_EQ(legend.scale_bar_metres, 2);
  const Count bar = CountColour(image, palette::kScaleBar, {{14, 220, 66, 239}});
  EXPECT_GT(bar.inside, 40);
  EXPECT_EQ(bar.outside, 0);
}

// An optimum layer (figure (c)): its dots in their own colour where they belong, the truth then lighter.
TEST(OsmesaRenderer, DrawsAnOptimumLayerAndTheTruthLighterBehindIt) {
  SKIP_WITHOUT_RENDERER();
  OsmesaRenderer renderer;
  MapScene scene = KnownScene();
  scene.landmarks_optimum = {Vector2(10, 8)};  // -> (220, 60)
  const Image image = DrawMap(scene, renderer, KnownOptions());
  const Count blue = CountColour(image, palette::kLandmarkOptimum, {{215, 55, 225, 65}});
  EXPECT_GE(blue.inside, 9);
  EXPECT_EQ(blue.outside, 0);
  const Box truth{215, 115, 225, 125};
  EXPECT_GE(CountColour(image, palette::kLandmarkTruthLight, {truth}).inside, 9);
  EXPECT_EQ(CountColour(image, palette::kLandmarkTruth, {}).inside +
                CountColour(image, palette::kLandmarkTruth, {}).outside,
            0);
  EXPECT_GE(CountColour(image, palette::kLandmark, {{115, 55, 125, 65}}).inside, 6);  // estimates unchanged
}

TEST(OsmesaRenderer, HighYIsAtTheTopOfTheImage) {
  SKIP_WITHOUT_RENDERER();
  OsmesaRenderer renderer;
  const Image image = DrawMap(KnownScene(), renderer, KnownOptions());
  const double red_row = CountColour(image, palette::kLandmark, {}).mean_row;
  const double blue_row = CountColour(image, palette::kTrajectory, {}).mean_row;
  EXPECT_LT(red_row, 100);   // y = 8: upper half
  EXPECT_GT(blue_row, 140);  // y = 2: lower half
  // And x to the right: the loop closure at x = 3 is in the left quarter.
  EXPECT_EQ(CountColour(image, palette::kLoopClosure, {{0, 0, 109, 239}}).outside, 0);
}

TEST(OsmesaRenderer, SameSceneSamePixels) {
  SKIP_WITHOUT_RENDERER();
  OsmesaRenderer first, second;
  const Image a = DrawMap(KnownScene(), first, KnownOptions());
  const Image b = DrawMap(KnownScene(), second, KnownOptions());
  const Image c = DrawMap(KnownScene(), first, KnownOptions());
  EXPECT_TRUE(a.rgba == b.rgba);
  EXPECT_TRUE(a.rgba == c.rgba);
}

TEST(OsmesaRenderer, RejectsImpossibleSizesAndReportsItsVersion) {
  SKIP_WITHOUT_RENDERER();
  OsmesaRenderer renderer;
  EXPECT_THROW(renderer.Begin(0, 10, {}, palette::kBackground), std::invalid_argument);
  EXPECT_THROW(renderer.Begin(20000, 10, {}, palette::kBackground), std::invalid_argument);
  EXPECT_THROW(renderer.Finish(), std::logic_error);
  EXPECT_NE(OsmesaVersion().find("Mesa"), std::string::npos);
}

// Pixels that differ between two images of one size, and their bounding box.
struct Difference {
  int pixels = 0;
  Box box{1 << 30, 1 << 30, -1, -1};
};
Difference Differ(const Image& a, const Image& b) {
  Difference d;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      if (a.at(x, y) == b.at(x, y)) continue;
      ++d.pixels;
      d.box = {std::min(d.box.x0, x), std::min(d.box.y0, y), std::max(d.box.x1, x), std::max(d.box.y1, y)};
    }
  return d;
}

TEST(Text, DrawsAStringInsideItsMeasuredBoxAndNowhereElse) {
  Image image{240, 60, std::vector<std::uint8_t>(240 * 60 * 4, 255)};
  const Image blank = image;
  const TextStyle style{20, palette::kScaleBar};
  const TextExtent extent = MeasureText("Loopbench 20 m", style);
  const PixelBox box = DrawText(&image, "Loopbench 20 m", 10, 40, style);
  ASSERT_FALSE(box.empty());
  EXPECT_NEAR(box.x0, 10 + extent.ink.x0, 0);  // measuring and drawing agree
  EXPECT_EQ(box.x1 - box.x0, extent.ink.x1 - extent.ink.x0);
  EXPECT_GE(box.x0, 10);
  EXPECT_LE(box.x0, 13);                          // 'L' starts at the pen
  EXPECT_NEAR(box.x1 - box.x0, 140, 30);          // about 14 glyphs of ~0.55 em
  EXPECT_NEAR(box.y0, 40 - 15, 2);                // cap and ascender height ~0.73 em
  EXPECT_NEAR(box.y1, 40 + 4, 2);                 // the descender of 'p'
  EXPECT_GT(extent.ascent + extent.descent, 20);  // the font's line is taller than the em
  const Difference d = Differ(image, blank);
  EXPECT_TRUE(d.box.x0 >= box.x0 && d.box.x1 <= box.x1 && d.box.y0 >= box.y0 && d.box.y1 <= box.y1);
  int dark = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) dark += image.at(x, y).r < 128;
  EXPECT_GT(dark, 300);  // strokes ~2 px wide
  EXPECT_LT(dark, (box.x1 - box.x0 + 1) * (box.y1 - box.y0 + 1) / 2);
  Image again = blank;
  DrawText(&again, "Loopbench 20 m", 10, 40, style);
  EXPECT_TRUE(again.rgba == image.rgba);
  EXPECT_TRUE(MeasureText("", style).ink.empty());
  EXPECT_GT(MeasureText("mm", style).advance, MeasureText("m", style).advance);
}

TEST(DrawMap, DrawsTheCaptionScaleBarLengthAndLegendIntoThePixels) {
  SKIP_WITHOUT_RENDERER();
  const std::unique_ptr<Renderer> renderer = MakeRenderer();
  DrawMapOptions o = KnownOptions();
  const Image bare = DrawMap(KnownScene(), *renderer, o);
  o.text = true;
  MapScene scene = KnownScene();
  const Image uncaptioned = DrawMap(scene, *renderer, o);
  scene.caption = "the known scene";
  const Image captioned = DrawMap(scene, *renderer, o);

  // The caption: bottom right, in the 20 px margin below the walls (row 220).
  const Difference caption = Differ(captioned, uncaptioned);
  EXPECT_GT(caption.pixels, 150);
  EXPECT_GE(caption.box.y0, 210);  // the bottom margin (its patch may cover the wall a little)
  EXPECT_GE(caption.box.x0, 220);
  EXPECT_LE(caption.box.x1, 439);
  int ink = 0;  // glyphs, not only the patch behind them
  for (int y = caption.box.y0; y <= caption.box.y1; ++y)
    for (int x = caption.box.x0; x <= caption.box.x1; ++x) ink += captioned.at(x, y).r < 100;
  EXPECT_GT(ink, 40);

  // The scale bar's length ("2 m") right of the bar (which ends at column 64), and the legend top right.
  const Difference text = Differ(uncaptioned, bare);
  int label = 0, legend = 0, elsewhere = 0;
  for (int y = 0; y < bare.height; ++y)
    for (int x = 0; x < bare.width; ++x) {
      if (uncaptioned.at(x, y) == bare.at(x, y)) continue;
      const bool in_label = x >= 64 && x <= 110 && y >= 220, in_legend = x >= 300 && y >= 18 && y <= 110;
      (in_label ? label : in_legend ? legend : elsewhere)++;
    }
  EXPECT_GT(label, 30);
  EXPECT_GT(legend, 400);  // five rows: walls, loop closures, trajectory, landmark truth and estimates
  EXPECT_EQ(elsewhere, 0) << text.pixels;
  int wall_swatch = 0;  // the legend's first row is the walls' colour
  for (int y = 18; y <= 40; ++y)
    for (int x = 300; x < 420; ++x) wall_swatch += uncaptioned.at(x, y) == palette::kWall;
  EXPECT_GT(wall_swatch, 5);
}

TEST(Scene, FromProblemSplitsOdometryAndLoopClosuresAndMatchesTruthById) {
  auto make = [](double shift) {
    Problem2DBuilder b("p.g2o");
    b.AddPose(10, SE2(0, 0, 0), 1);
    b.AddPose(12, SE2(2 + shift, 0, 0), 2);
    b.AddPose(11, SE2(1, shift, 0), 3);
    b.AddPoint(20, Vector2(1, 1 + shift), 4);
    b.AddEdge(10, 11, SE2(1, 0, 0), Matrix3::Identity(), 5);
    b.AddEdge(11, 12, SE2(1, 0, 0), Matrix3::Identity(), 6);
    b.AddEdge(12, 10, SE2(-2, 0, 0), Matrix3::Identity(), 7);
    b.AddObservation(11, 20, Vector2(0, 1), Matrix2::Identity(), 8);
    return std::move(b).Build();
  };
  const Problem2D estimate = make(0.5), truth = make(0);
  const MapScene s = MapSceneFromProblem(estimate, &truth);
  ASSERT_EQ(s.trajectory.size(), 3u);
  EXPECT_EQ(s.trajectory[1], Vector2(1, 0.5));  // id order: 10, 11, 12
  EXPECT_EQ(s.odometry_edges.size(), 2u);
  EXPECT_EQ(s.loop_closures.size(), 1u);
  ASSERT_EQ(s.truth_trajectory.size(), 3u);
  EXPECT_EQ(s.truth_trajectory[1], Vector2(1, 0));
  ASSERT_EQ(s.landmarks_truth.size(), 1u);
  EXPECT_EQ(s.landmarks_truth[0], Vector2(1, 1));
  EXPECT_NE(s.caption.find("3 poses, 1 landmarks, 2 odometry edges, 1 loop closures"), std::string::npos);
}

using ReadBack = loopbench::testing::PngReadBack;
ReadBack ReadPngFile(const std::string& path) { return loopbench::testing::ReadPngBack(path); }

TEST(Png, RoundTripsPixelsAndTextChunks) {
  SKIP_WITHOUT_RENDERER();
  OsmesaRenderer renderer;
  const Image image = DrawMap(KnownScene(), renderer, KnownOptions());
  const std::string path = Temp("map.png");
  const std::map<std::string, std::string> text = {
      {"Caption", "known scene"}, {"git_sha", "abc123"}, {"Comment", "M\xc3\xbcnchen (UTF-8)"}};
  WritePng(image, path, text);
  const ReadBack r = ReadPngFile(path);
  EXPECT_EQ(r.width, 440);
  EXPECT_EQ(r.height, 240);
  EXPECT_TRUE(r.rgba == image.rgba);
  EXPECT_EQ(r.text, text);

  // Same pixels and text, same bytes.
  const std::string again = Temp("again.png");
  WritePng(image, again, text);
  EXPECT_EQ(Slurp(path), Slurp(again));

  // Transparency survives (RGBA is written when some pixel is not opaque).
  const Image translucent{2, 1, {255, 0, 0, 255, 0, 0, 255, 128}};
  WritePng(translucent, again);
  EXPECT_TRUE(ReadPngFile(again).rgba == translucent.rgba);
}

TEST(Png, ErrorsNameThePath) {
  const Image image{1, 1, {0, 0, 0, 255}};
  const std::string missing_dir = Temp("no/such/dir/map.png");
  try {
    WritePng(image, missing_dir);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), missing_dir);
  }
  const std::string path = Temp("bad.png");
  EXPECT_THROW(WritePng(image, path, {{" leading space", "x"}}), InputError);
  EXPECT_THROW(WritePng(image, path, {{std::string(80, 'k'), "x"}}), InputError);
  EXPECT_THROW(WritePng(Image{2, 2, {0, 0, 0}}, path), InputError);
}

std::string WriteFile(const std::string& name, const std::string& text) {
  const std::string path = Temp(name);
  std::ofstream(path) << text;
  return path;
}

TEST(FloorPlan, ReadsWallsAndDoors) {
  const FloorPlan plan = ReadFloorPlan(
      WriteFile("plan.json", R"({"walls": [[0, 0, 10, 0], [10, 0, 10, 5.5]], "doors": [[1, 0, 2, 0]]})"));
  ASSERT_EQ(plan.walls.size(), 2u);
  EXPECT_EQ(plan.walls[1].b, Vector2(10, 5.5));
  ASSERT_EQ(plan.doors.size(), 1u);
  EXPECT_TRUE(ReadFloorPlan(WriteFile("empty.json", R"({"walls": []})")).walls.empty());
}

TEST(FloorPlan, ErrorsNameTheFile) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"syntax.json", "{\"walls\": [\n[0, 0, 1, 1],\n oops]}"},
      {"array.json", "[[0, 0, 1, 1]]"},
      {"nowalls.json", R"({"doors": []})"},
      {"short.json", R"({"walls": [[0, 0, 1]]})"},
      {"string.json", R"({"walls": [[0, 0, "1", 1]]})"},
      {"doors.json", R"({"walls": [], "doors": 3})"},
  };
  for (const auto& [name, text] : bad) {
    const std::string path = WriteFile(name, text);
    try {
      ReadFloorPlan(path);
      ADD_FAILURE() << name << ": no error";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), path) << name;
      EXPECT_EQ(std::string(e.what()).rfind(path, 0), 0u) << e.what();
      EXPECT_EQ(e.line(), name == "syntax.json" ? 3 : 0) << e.what();
    }
  }
  EXPECT_THROW(ReadFloorPlan(Temp("missing.json")), InputError);
}

// The command, run as a user would.
int RunCli(const std::string& args, const std::string& env = "") {
  const std::string command =
      env + " " + LOOPBENCH_CLI + " " + args + " >" + Temp("out") + " 2>" + Temp("err");
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

const char* kGraph =
    "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nVERTEX_SE2 2 1 1 1.5707963267948966\nVERTEX_XY 5 2 2\n"
    "EDGE_SE2 0 1 1 0 0 10 0 0 10 0 10\nEDGE_SE2 1 2 0 1 1.5707963267948966 10 0 0 10 0 10\n"
    "EDGE_SE2 2 0 -1 1 1.5707963267948966 5 0 0 5 0 5\nEDGE_SE2_XY 2 5 1 -1 10 0 10\n";

TEST(RenderCli, RenderWritesAPngWithProvenance) {
  SKIP_WITHOUT_RENDERER();
  const std::string in = WriteFile("g.g2o", kGraph),
                    plan = WriteFile("plan.json", R"({"walls": [[-1, -1, 3, -1]]})");
  const std::string out = Temp("map.png");
  ASSERT_EQ(RunCli("render --in " + in + " --truth " + in + " --plan " + plan + " --out " + out +
                   " --size 320x200 --caption 'three poses'"),
            0);
  const ReadBack r = ReadPngFile(out);
  EXPECT_EQ(r.width, 320);
  EXPECT_EQ(r.height, 200);
  EXPECT_EQ(r.text.at("Caption"), "three poses");
  EXPECT_EQ(r.text.at("input"), in);
  EXPECT_EQ(r.text.at("input_sha256").size(), 64u);
  EXPECT_EQ(r.text.at("truth_sha256"), r.text.at("input_sha256"));
  EXPECT_EQ(r.text.at("plan_sha256").size(), 64u);
  for (const char* key : {"git_sha", "options", "Software", "Renderer", "ScaleBar", "Legend"})
    EXPECT_EQ(r.text.count(key), 1u) << key;
}

TEST(RenderCli, RenderExitCodes) {
  SKIP_WITHOUT_RENDERER();
  const std::string in = WriteFile("g.g2o", kGraph), out = Temp("map.png");
  EXPECT_EQ(RunCli("render --help"), 0);
  EXPECT_EQ(RunCli("render --in " + in), 2);  // --out is required
  for (const char* size : {"big", "100", "100x", "0x100", "100x20000", "-5x5"})
    EXPECT_EQ(RunCli("render --in " + in + " --out " + out + " --size " + size), 2) << size;
  EXPECT_EQ(RunCli("render --in " + Temp("missing.g2o") + " --out " + out), 3);
  EXPECT_EQ(RunCli("render --in " + WriteFile("bad.g2o", "VERTEX_SE2 0 0 zero 0\n") + " --out " + out), 3);
  EXPECT_EQ(RunCli("render --in " + in + " --plan " + WriteFile("plan.json", "{") + " --out " + out), 3);
  EXPECT_EQ(RunCli("render --in " + in + " --out " + Temp("no/such/dir/map.png")), 3);
}

TEST(RenderCli, OnlyCommandsThatDrawLoadOsmesaAndFreeType) {
  SKIP_WITHOUT_RENDERER();
  const std::string in = WriteFile("g.g2o", kGraph);
  ASSERT_EQ(RunCli("stats " + in, "LD_DEBUG=libs"), 0);
  EXPECT_EQ(Slurp(Temp("err")).find("libOSMesa"), std::string::npos);
  EXPECT_EQ(Slurp(Temp("err")).find("libfreetype"), std::string::npos);
  ASSERT_EQ(RunCli("render --in " + in + " --out " + Temp("map.png") + " --size 64x64", "LD_DEBUG=libs"), 0);
  EXPECT_NE(Slurp(Temp("err")).find("libOSMesa"), std::string::npos);  // the checks above can see them
  EXPECT_NE(Slurp(Temp("err")).find("libfreetype"), std::string::npos);
}

TEST(RenderCli, WithoutTheRendererExitsFourSayingWhy) {
  const std::string in = WriteFile("g.g2o", kGraph), out = Temp("map.png");
  if (HaveRenderer()) {
    EXPECT_EQ(RunCli("render --in " + in + " --out " + out, "LOOPBENCH_OSMESA_MODULE=" + Temp("none.so")), 4);
    EXPECT_NE(Slurp(Temp("err")).find("cannot load libloopbench_osmesa.so"), std::string::npos)
        << Slurp(Temp("err"));
  } else {
    EXPECT_EQ(RunCli("render --in " + in + " --out " + out), 4);
    EXPECT_NE(Slurp(Temp("err")).find("built without OSMesa: rebuild with -DLOOPBENCH_WITH_OSMESA=ON"),
              std::string::npos)
        << Slurp(Temp("err"));
  }
  EXPECT_FALSE(std::filesystem::exists(out));
  // solve --frames too, at its first frame.
  const std::string poses =
      WriteFile("poses.g2o", "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nEDGE_SE2 0 1 1 0 0 10 0 0 10 0 10\n");
  const std::string env = HaveRenderer() ? "LOOPBENCH_OSMESA_MODULE=" + Temp("none.so") : "";
  EXPECT_EQ(RunCli("solve --engine sgd --iterations 2 --in " + poses + " --frames " + Temp("frames"), env), 4)
      << Slurp(Temp("err"));
}

TEST(RenderCli, VideoNeedsFramesAndFfmpeg) {
  const std::string dir = FreshDir("frames");
  EXPECT_EQ(RunCli("video --help"), 0);
  EXPECT_EQ(RunCli("video " + dir + " " + Temp("out.mp4") + " --fps 0"), 2);
  EXPECT_EQ(RunCli("video " + Temp("missing") + " " + Temp("out.mp4")), 3);
  EXPECT_EQ(RunCli("video " + dir + " " + Temp("out.mp4")), 3);  // no frames
  std::ofstream(dir + "/frame_00000.png") << "not really a png";

  // No ffmpeg on PATH: exit 4 with a clear message.
  const std::string empty = FreshDir("empty_bin");
  EXPECT_EQ(RunCli("video " + dir + " " + Temp("out.mp4"), "PATH=" + empty), 4);
  EXPECT_NE(Slurp(Temp("err")).find("ffmpeg is not on PATH"), std::string::npos) << Slurp(Temp("err"));

  // A stand-in ffmpeg that records its arguments.
  const std::string bin = FreshDir("bin"), args = Temp("args");
  std::ofstream(bin + "/ffmpeg") << "#!/bin/sh\nprintf '%s\\n' \"$@\" > " << args << "\n";
  chmod((bin + "/ffmpeg").c_str(), 0755);
  EXPECT_EQ(RunCli("video " + dir + " " + Temp("out.mp4") + " --fps 12", "PATH=" + bin + ":/usr/bin:/bin"),
            0);
  EXPECT_EQ(Slurp(args), "-y\n-framerate\n12\n-i\n" + dir +
                             "/frame_%05d.png\n-c:v\nlibx264\n-pix_fmt\nyuv420p\n-vf\n"
                             "pad=ceil(iw/2)*2:ceil(ih/2)*2\n" +
                             Temp("out.mp4") + "\n");

  // ffmpeg failing is bad input.
  std::ofstream(bin + "/ffmpeg") << "#!/bin/sh\nexit 1\n";
  EXPECT_EQ(RunCli("video " + dir + " " + Temp("out.mp4"), "PATH=" + bin + ":/usr/bin:/bin"), 3);
}

}  // namespace
}  // namespace loopbench
