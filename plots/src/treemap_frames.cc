#include "loopbench/plots/treemap_frames.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>
#include <stdexcept>
#include <system_error>

#include "loopbench/model/input_error.h"
#include "loopbench/plots/osmesa_renderer.h"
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

TreemapFrameWriter::TreemapFrameWriter(FrameOptions options, const Problem2D& problem, const Problem2D* truth,
                                       const FloorPlan* plan)
    : options_(std::move(options)),
      source_(problem.source),
      total_steps_(static_cast<int>(problem.poses.size())) {
  if (std::string why; !options_.IsValid(&why)) throw std::invalid_argument("FrameOptions: " + why);
  const size_t n = problem.poses.size(), m = problem.points.size();
  edges_of_.resize(n);
  landmarks_of_.resize(n);
  pose_seen_.assign(n, 0);
  point_seen_.assign(m, 0);
  odometry_ = problem.OdometryMask();
  for (size_t e = 0; e < problem.edges.size(); ++e) {
    edge_from_.push_back(problem.edges[e].from);
    edge_to_.push_back(problem.edges[e].to);
    edges_of_[static_cast<size_t>(problem.edges[e].from)].push_back(static_cast<int>(e));
    edges_of_[static_cast<size_t>(problem.edges[e].to)].push_back(static_cast<int>(e));
  }
  for (const Observation& obs : problem.observations)
    landmarks_of_[static_cast<size_t>(obs.pose)].push_back(obs.point);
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

void TreemapFrameWriter::Observe(const Slam2DDriver& driver, const Slam2DStepRecord& record) {
  const int pose = record.pose;
  if (pose < 0 || pose >= total_steps_ || pose_seen_[static_cast<size_t>(pose)])
    throw std::invalid_argument("TreemapFrameWriter: step of an unknown or repeated pose " +
                                std::to_string(pose));
  pose_seen_[static_cast<size_t>(pose)] = 1;
  poses_.push_back(pose);
  for (int e : edges_of_[static_cast<size_t>(pose)]) {
    const int other = edge_from_[static_cast<size_t>(e)] == pose ? edge_to_[static_cast<size_t>(e)]
                                                                 : edge_from_[static_cast<size_t>(e)];
    if (pose_seen_[static_cast<size_t>(other)]) edges_.push_back(e);
  }
  for (int j : landmarks_of_[static_cast<size_t>(pose)]) {
    if (!point_seen_[static_cast<size_t>(j)]) points_.push_back(j);
    point_seen_[static_cast<size_t>(j)] = 1;
  }
  const int done = steps_observed();
  if (done % options_.every == 0 || done == total_steps_) Write(driver, record);
}

MapScene TreemapFrameWriter::Scene(const Slam2DDriver& driver) const {
  MapScene scene;
  scene.walls = walls_;
  scene.doors = doors_;
  for (int p : poses_) {
    scene.trajectory.push_back(driver.PoseEstimate(p).translation());
    if (!std::isnan(truth_pose_[static_cast<size_t>(p)].x()))
      scene.truth_trajectory.push_back(truth_pose_[static_cast<size_t>(p)]);
  }
  for (int e : edges_) {
    const Segment s{driver.PoseEstimate(edge_from_[static_cast<size_t>(e)]).translation(),
                    driver.PoseEstimate(edge_to_[static_cast<size_t>(e)]).translation()};
    (odometry_[static_cast<size_t>(e)] ? scene.odometry_edges : scene.loop_closures).push_back(s);
  }
  for (int j : points_) {
    if (driver.HasLandmark(j)) scene.landmarks.push_back(driver.LandmarkEstimate(j));
    if (!std::isnan(truth_point_[static_cast<size_t>(j)].x()))
      scene.landmarks_truth.push_back(truth_point_[static_cast<size_t>(j)]);
  }
  scene.caption = source_ + ": step " + std::to_string(steps_observed()) + " of " +
                  std::to_string(total_steps_) + ", " + std::to_string(scene.landmarks.size()) + " landmarks";
  // Landmark worlds close their loops through re-observed landmarks, not edges: "0 loop closures" would
  // mislead.
  if (!scene.loop_closures.empty())
    scene.caption += ", " + std::to_string(scene.loop_closures.size()) + " loop closures";
  return scene;
}

void TreemapFrameWriter::Write(const Slam2DDriver& driver, const Slam2DStepRecord& record) {
  const std::string path = (std::filesystem::path(options_.dir) / FrameWriter::FrameName(frames_)).string();
  if (frames_ >= kMaxFrames)
    throw InputError(path, 0, "more than 100000 frames: choose a larger every (--every)");
  const MapScene scene = Scene(driver);
  const SE2 current = driver.PoseEstimate(record.pose);
  const double progress = static_cast<double>(steps_observed()) / std::max(total_steps_, 1);
  DrawMapOptions draw;
  draw.width = options_.width;
  draw.height = options_.height;
  draw.content = world_;
  // Line widths grow with the frame (1 at 720 px) so small README frames and 4K ones read alike.
  draw.line_scale = static_cast<float>(std::max(0.75, std::min(draw.width, draw.height) / 720.0));
  const float k = draw.line_scale;
  const double metres_per_pixel =
      FitBounds(world_, draw.width, draw.height, draw.margin_px).width() / draw.width;
  OsmesaRenderer osmesa;
  OverlayRenderer renderer(osmesa, [&](Renderer& r, const Bounds& world) {
    std::vector<Segment> rays;
    for (int j : landmarks_of_[static_cast<size_t>(record.pose)])
      if (driver.HasLandmark(j)) rays.push_back({current.translation(), driver.LandmarkEstimate(j)});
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
  text["Renderer"] = OsmesaVersion();
  text["frame"] = std::to_string(frames_);
  text["step"] = std::to_string(steps_observed());
  text["iteration"] = text["step"];
  text["steps"] = std::to_string(total_steps_);
  text["pose_index"] = std::to_string(record.pose);
  text["landmarks"] = std::to_string(scene.landmarks.size());
  text["leaves"] = std::to_string(record.leaves);
  text["step_seconds"] = Number(record.total_seconds());
  const auto caption = options_.text.find("Caption");
  text["Caption"] =
      (caption == options_.text.end() ? scene.caption : caption->second + "; " + scene.caption) +
      "; step time " + Number(1e3 * record.total_seconds(), "%.3f") + " ms";
  WritePng(image, path, text);
  ++frames_;
}

}  // namespace loopbench
