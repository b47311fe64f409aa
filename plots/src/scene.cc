#include "loopbench/plots/scene.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "map_text.h"

namespace loopbench {
namespace {

std::string Number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", value);
  return text;
}

std::string Hex(Colour c) {
  char text[8];
  std::snprintf(text, sizeof text, "#%02x%02x%02x", c.r, c.g, c.b);
  return text;
}

// The largest 1, 2 or 5 times a power of ten that is at most `limit` (> 0).
double NiceLength(double limit) {
  const double decade = std::pow(10.0, std::floor(std::log10(limit)));
  for (double step : {5.0, 2.0, 1.0})
    if (step * decade <= limit) return step * decade;
  return decade;
}

void ExtendSegments(const std::vector<Segment>& segments, Bounds* b) {
  for (const Segment& s : segments) {
    b->Extend(s.a);
    b->Extend(s.b);
  }
}

std::vector<Segment> Polyline(const std::vector<Vector2>& points) {
  std::vector<Segment> segments;
  for (size_t i = 1; i < points.size(); ++i) segments.push_back({points[i - 1], points[i]});
  return segments;
}

// Lines with round caps, so that wall corners close.
void DrawCapped(Renderer& r, const std::vector<Segment>& segments, Colour colour, float width) {
  if (segments.empty()) return;
  r.DrawLines(segments, colour, width);
  std::vector<Vector2> ends;
  ends.reserve(segments.size() * 2);
  for (const Segment& s : segments) {
    ends.push_back(s.a);
    ends.push_back(s.b);
  }
  r.DrawPoints(ends, colour, width);
}

}  // namespace

std::map<std::string, std::string> MapLegend::TextChunks() const {
  std::map<std::string, std::string> text;
  if (scale_bar_metres > 0)
    text["ScaleBar"] = Number(scale_bar_metres) + " m (bottom left, ticks at 0, 1/2, 1)";
  text["WorldBounds"] = "x " + Number(world.min_x) + " .. " + Number(world.max_x) + ", y " +
                        Number(world.min_y) + " .. " + Number(world.max_y) + " m; " +
                        Number(metres_per_pixel) + " m per pixel";
  text["Legend"] =
      "walls " + Hex(palette::kWall) + ", doors " + Hex(palette::kDoor) + ", odometry edges " +
      Hex(palette::kOdometry) + ", loop closures " + Hex(palette::kLoopClosure) + ", true trajectory " +
      Hex(palette::kTruthTrajectory) + ", trajectory " + Hex(palette::kTrajectory) + ", ellipses " +
      Hex(palette::kEllipse) + ", landmark truth " + Hex(palette::kLandmarkTruth) + ", landmark estimates " +
      Hex(palette::kLandmark) + ", scale bar " + Hex(palette::kScaleBar) + ", landmark optimum " +
      Hex(palette::kLandmarkOptimum) + " (the truth then " + Hex(palette::kLandmarkTruthLight) + ")";
  return text;
}

Bounds SceneBounds(const MapScene& scene) {
  Bounds b{0, 0, -1, -1};  // empty
  ExtendSegments(scene.walls, &b);
  ExtendSegments(scene.doors, &b);
  ExtendSegments(scene.odometry_edges, &b);
  ExtendSegments(scene.loop_closures, &b);
  for (const auto* points : {&scene.landmarks, &scene.landmarks_truth, &scene.landmarks_optimum,
                             &scene.trajectory, &scene.truth_trajectory})
    for (const Vector2& p : *points) b.Extend(p);
  for (const CovarianceEllipse& e : scene.ellipses) b.Extend(e.centre);
  return b;
}

Image DrawMap(const MapScene& scene, Renderer& r, const DrawMapOptions& o, MapLegend* legend) {
  const Bounds world = FitBounds(o.content ? *o.content : SceneBounds(scene), o.width, o.height, o.margin_px);
  const double metres_per_pixel = world.width() / o.width;
  const float k = o.line_scale;
  r.Begin(o.width, o.height, world, palette::kBackground);
  DrawCapped(r, scene.walls, palette::kWall, 3.0f * k);
  DrawCapped(r, scene.doors, palette::kDoor, 3.0f * k);
  if (o.odometry_edges && !scene.odometry_edges.empty())
    r.DrawLines(scene.odometry_edges, palette::kOdometry, 3.0f * k);
  if (o.loop_closures && !scene.loop_closures.empty())
    r.DrawLines(scene.loop_closures, palette::kLoopClosure, 1.0f * k);
  if (scene.truth_trajectory.size() > 1)
    r.DrawLines(Polyline(scene.truth_trajectory), palette::kTruthTrajectory, 1.5f * k);
  if (scene.trajectory.size() > 1) r.DrawLines(Polyline(scene.trajectory), palette::kTrajectory, 1.5f * k);
  if (!scene.ellipses.empty()) r.DrawEllipses(scene.ellipses, palette::kEllipse, 1.0f * k, o.ellipse_sigma);
  const bool optimum = !scene.landmarks_optimum.empty();
  if (!scene.landmarks_truth.empty())
    r.DrawPoints(scene.landmarks_truth, optimum ? palette::kLandmarkTruthLight : palette::kLandmarkTruth,
                 5.0f * k);
  if (optimum) r.DrawPoints(scene.landmarks_optimum, palette::kLandmarkOptimum, 5.0f * k);
  if (!scene.landmarks.empty()) r.DrawPoints(scene.landmarks, palette::kLandmark, 4.0f * k);

  double bar = 0;
  if (o.scale_bar) {
    // About a fifth of the width, a round number of metres, in the bottom-left margin.
    bar = NiceLength(0.2 * world.width());
    const double x0 = world.min_x + std::max(o.margin_px, 8) * metres_per_pixel;
    const double y0 = world.min_y + std::max(0.5 * o.margin_px, 6.0) * metres_per_pixel;
    const double tick = 5.0 * k * metres_per_pixel;
    std::vector<Segment> lines{{Vector2(x0, y0), Vector2(x0 + bar, y0)}};
    for (double f : {0.0, 0.5, 1.0}) {
      const double h = f == 0.5 ? 0.6 * tick : tick;
      lines.push_back({Vector2(x0 + f * bar, y0 - h), Vector2(x0 + f * bar, y0 + h)});
    }
    r.DrawLines(lines, palette::kScaleBar, 2.0f * k);
  }
  if (legend) *legend = {world, metres_per_pixel, bar};
  Image image = r.Finish();
  if (o.text) {
    const internal::ScaleBarPixels pixels{static_cast<double>(std::max(o.margin_px, 8)),
                                          o.height - std::max(0.5 * o.margin_px, 6.0), bar / metres_per_pixel,
                                          bar};
    internal::DrawMapText(scene, o, pixels, &image);
  }
  return image;
}

MapScene MapSceneFromProblem(const Problem2D& problem, const Problem2D* truth) {
  MapScene scene;
  const std::vector<int> order = problem.PosesById();
  for (int i : order) scene.trajectory.push_back(problem.poses[i].estimate.translation());
  const std::vector<bool> odometry = problem.OdometryMask();
  for (size_t e = 0; e < problem.edges.size(); ++e) {
    const PoseEdge& edge = problem.edges[e];
    const Segment s{problem.poses[edge.from].estimate.translation(),
                    problem.poses[edge.to].estimate.translation()};
    (odometry[e] ? scene.odometry_edges : scene.loop_closures).push_back(s);
  }
  for (const PointVertex& p : problem.points) scene.landmarks.push_back(p.estimate);
  scene.caption = problem.source + ": " + std::to_string(problem.poses.size()) + " poses, " +
                  std::to_string(problem.points.size()) + " landmarks, " +
                  std::to_string(scene.odometry_edges.size()) + " odometry edges, " +
                  std::to_string(scene.loop_closures.size()) + " loop closures";
  if (truth) {
    for (int i : order)
      if (const int t = truth->FindPose(problem.poses[i].id); t >= 0)
        scene.truth_trajectory.push_back(truth->poses[t].estimate.translation());
    for (const PointVertex& p : problem.points)
      if (const int t = truth->FindPoint(p.id); t >= 0)
        scene.landmarks_truth.push_back(truth->points[t].estimate);
    scene.caption += "; ground truth from " + truth->source;
  }
  return scene;
}

}  // namespace loopbench
