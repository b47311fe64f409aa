#include "loopbench/plots/growing_map_frames.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>
#include <stdexcept>
#include <system_error>

#include "loopbench/model/input_error.h"
#include "loopbench/plots/png.h"

namespace loopbench {
namespace {

constexpr int kMaxFrames = 100000;  // frame_%05d.png
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string Number(double value, const char* format = "%.10g") {
  char text[32];
  std::snprintf(text, sizeof text, format, value);
  return text;
}

std::string Hex(Colour c) {
  char text[8];
  std::snprintf(text, sizeof text, "#%02x%02x%02x", c.r, c.g, c.b);
  return text;
}

// Forwards to `inner` and draws `overlay` last, on top of everything DrawMap drew (DrawMap ends with
// Finish, so this is the only way to draw after its scale bar without copying DrawMap).
class OverlayRenderer : public Renderer {
 public:
  OverlayRenderer(Renderer& inner, std::function<void(Renderer&, const Bounds&)> overlay)
      : inner_(inner), overlay_(std::move(overlay)) {}
  void Begin(int width, int height, const Bounds& world, Colour background) override {
    world_ = world;
    inner_.Begin(width, height, world, background);
  }
  void DrawLines(std::span<const Segment> segments, Colour colour, float width_px) override {
    inner_.DrawLines(segments, colour, width_px);
  }
  void DrawPoints(std::span<const Vector2> points, Colour colour, float size_px) override {
    inner_.DrawPoints(points, colour, size_px);
  }
  Image Finish() override {
    overlay_(inner_, world_);
    return inner_.Finish();
  }

 private:
  Renderer& inner_;
  std::function<void(Renderer&, const Bounds&)> overlay_;
  Bounds world_;
};

}  // namespace

GrowingMapFrameWriter::GrowingMapFrameWriter(FrameOptions options, const Problem2D& problem,
                                             const Problem2D* truth, const FloorPlan* plan)
    : options_(std::move(options)),
      source_(problem.source),
      total_steps_(static_cast<int>(problem.poses.size())) {
  if (std::string why; !options_.IsValid(&why)) throw std::invalid_argument("FrameOptions: " + why);
  renderer_ = MakeRenderer();  // a build without one fails here, before the engine runs
  const size_t n = problem.poses.size(), m = problem.points.size();
  truth_pose_.assign(n, Vector2(kNaN, kNaN));
  truth_point_.assign(m, Vector2(kNaN, kNaN));
  if (truth != nullptr) {
    for (size_t i = 0; i < n; ++i)
      if (const int t = truth->FindPose(problem.poses[i].id); t >= 0)
        truth_pose_[i] = truth->poses[static_cast<size_t>(t)].estimate.translation();
    for (size_t j = 0; j < m; ++j)
      if (const int t = truth->FindPoint(problem.points[j].id); t >= 0)
        truth_point_[j] = truth->points[static_cast<size_t>(t)].estimate;
  }
  if (plan != nullptr) walls_ = plan->walls, doors_ = plan->doors;

  world_ = FrameBounds(problem, truth, 0.0);
  for (const std::vector<Segment>* segments : {&walls_, &doors_})
    for (const Segment& s : *segments) world_.Extend(s.a), world_.Extend(s.b);
  if (!world_.empty()) {
    const double pad = 0.1 * std::max(world_.width(), world_.height());
    world_ = {world_.min_x - pad, world_.min_y - pad, world_.max_x + pad, world_.max_y + pad};
  }

  std::error_code ec;
  std::filesystem::create_directories(options_.dir, ec);
  if (ec || !std::filesystem::is_directory(options_.dir))
    throw InputError(options_.dir, 0, "cannot create the frames directory" + (ec ? ": " + ec.message() : ""));
  // Frames of an earlier, longer run would otherwise trail this run's in the video.
  for (int i = 0; i < kMaxFrames; ++i) {
    if (!std::filesystem::remove(std::filesystem::path(options_.dir) / FrameWriter::FrameName(i), ec)) break;
  }
}

bool GrowingMapFrameWriter::Due(int steps) const {
  return steps % options_.every == 0 || steps == total_steps_;
}

void GrowingMapFrameWriter::Check(const MapSnapshot& snapshot) const {
  auto fail = [](const std::string& why) { throw std::invalid_argument("GrowingMapFrameWriter: " + why); };
  if (snapshot.poses.empty()) fail("a snapshot without poses");
  for (const MapSnapshot::Pose& p : snapshot.poses)
    if (p.index < 0 || p.index >= total_steps_) fail("pose index " + std::to_string(p.index) + " unknown");
  const int n = static_cast<int>(snapshot.poses.size());
  for (const MapSnapshot::Edge& e : snapshot.edges)
    if (e.from < 0 || e.from >= n || e.to < 0 || e.to >= n) fail("an edge outside the snapshot's poses");
  for (const MapSnapshot::Landmark& l : snapshot.landmarks)
    if (l.index < 0 || l.index >= static_cast<int>(truth_point_.size()))
      fail("point index " + std::to_string(l.index) + " unknown");
}

MapScene GrowingMapFrameWriter::Scene(const MapSnapshot& snapshot) const {
  Check(snapshot);
  MapScene scene;
  scene.walls = walls_;
  scene.doors = doors_;
  for (const MapSnapshot::Pose& p : snapshot.poses) {
    scene.trajectory.push_back(p.estimate.translation());
    if (!std::isnan(truth_pose_[static_cast<size_t>(p.index)].x()))
      scene.truth_trajectory.push_back(truth_pose_[static_cast<size_t>(p.index)]);
  }
  for (const MapSnapshot::Edge& e : snapshot.edges) {
    const Segment s{snapshot.poses[static_cast<size_t>(e.from)].estimate.translation(),
                    snapshot.poses[static_cast<size_t>(e.to)].estimate.translation()};
    (e.odometry ? scene.odometry_edges : scene.loop_closures).push_back(s);
  }
  for (const MapSnapshot::Landmark& l : snapshot.landmarks) {
    if (l.estimate.allFinite()) scene.landmarks.push_back(l.estimate);
    if (!std::isnan(truth_point_[static_cast<size_t>(l.index)].x()))
      scene.landmarks_truth.push_back(truth_point_[static_cast<size_t>(l.index)]);
  }
  scene.caption = source_ + ": step " + std::to_string(snapshot.steps) + " of " +
                  std::to_string(total_steps_) + ", " + std::to_string(scene.landmarks.size()) + " landmarks";
  // Landmark worlds close their loops through re-observed landmarks, not edges: "0 loop closures" would
  // mislead.
  if (!scene.loop_closures.empty())
    scene.caption += ", " + std::to_string(scene.loop_closures.size()) + " loop closures";
  return scene;
}

void GrowingMapFrameWriter::Write(const MapSnapshot& snapshot) {
  const std::string path = (std::filesystem::path(options_.dir) / FrameWriter::FrameName(frames_)).string();
  if (frames_ >= kMaxFrames)
    throw InputError(path, 0, "more than 100000 frames: choose a larger every (--every)");
  MapScene scene = Scene(snapshot);
  const auto caption = options_.text.find("Caption");
  if (caption != options_.text.end()) scene.caption = caption->second + "; " + scene.caption;
  if (!std::isnan(snapshot.step_seconds))
    scene.caption += "; step time " + Number(1e3 * snapshot.step_seconds, "%.3f") + " ms";
  const SE2 current = snapshot.poses.back().estimate;
  const double progress = static_cast<double>(snapshot.steps) / std::max(total_steps_, 1);
  DrawMapOptions draw;
  draw.width = options_.width;
  draw.height = options_.height;
  draw.content = world_;
  draw.extra_legend = {{"current pose", palette::kCurrentPose}};
  // Line widths grow with the frame (1 at 720 px) so small README frames and 4K ones read alike.
  draw.line_scale = static_cast<float>(std::max(0.75, std::min(draw.width, draw.height) / 720.0));
  const float k = draw.line_scale;
  const double metres_per_pixel =
      FitBounds(world_, draw.width, draw.height, draw.margin_px).width() / draw.width;
  OverlayRenderer renderer(*renderer_, [&](Renderer& r, const Bounds& world) {
    std::vector<Segment> rays;
    for (const Vector2& end : snapshot.current_rays) rays.push_back({current.translation(), end});
    if (!rays.empty()) r.DrawLines(rays, palette::kCurrentPose, 1.0f * k);
    const Vector2 nose =
        current.translation() +
        12.0 * k * metres_per_pixel * Vector2(std::cos(current.theta()), std::sin(current.theta()));
    const std::vector<Segment> heading{{current.translation(), nose}};
    r.DrawLines(heading, palette::kCurrentPose, 3.0f * k);
    const std::vector<Vector2> dot{current.translation()};
    r.DrawPoints(dot, palette::kCurrentPose, 11.0f * k);
    // Progress: a bar along the top margin, the whole width at the last step.
    const double y = world.max_y - 0.5 * draw.margin_px * metres_per_pixel;
    const double x0 = world.min_x + draw.margin_px * metres_per_pixel;
    const double x1 = world.max_x - draw.margin_px * metres_per_pixel;
    const std::vector<Segment> track{{Vector2(x0, y), Vector2(x1, y)}};
    const std::vector<Segment> done{{Vector2(x0, y), Vector2(x0 + progress * (x1 - x0), y)}};
    r.DrawLines(track, palette::kProgressTrack, 4.0f * k);
    r.DrawLines(done, palette::kCurrentPose, 4.0f * k);
  });
  MapLegend legend;
  const Image image = DrawMap(scene, renderer, draw, &legend);

  std::map<std::string, std::string> text = options_.text;
  text.merge(legend.TextChunks());
  text["Legend"] += ", current pose (dot, heading, rays to its observations) and progress bar " +
                    Hex(palette::kCurrentPose);
  text["Renderer"] = RendererVersion();
  text["frame"] = std::to_string(frames_);
  for (const auto& [key, value] : snapshot.text) text[key] = value;
  text["step"] = std::to_string(snapshot.steps);
  text["iteration"] = text["step"];
  text["steps"] = std::to_string(total_steps_);
  text["pose_index"] = std::to_string(snapshot.poses.back().index);
  text["landmarks"] = std::to_string(scene.landmarks.size());
  if (!std::isnan(snapshot.step_seconds)) text["step_seconds"] = Number(snapshot.step_seconds);
  text["Caption"] = scene.caption;
  WritePng(image, path, text);
  ++frames_;
}

}  // namespace loopbench
