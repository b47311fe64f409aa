#pragma once

// What a 2-D world map shows, and how it is drawn. Every element has a fixed colour (palette below), so that
// maps from different runs, engines and papers read the same way; elements are drawn bottom to top in the
// palette's order. Colours and default sizes: docs/figures.md §Map colours and sizes. The caption, the
// scale bar's length and a legend of what the map shows are drawn as text on top (text.h) and also go into
// the PNG's text chunks (MapLegend::TextChunks).

#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "loopbench/model/problem2d.h"
#include "loopbench/plots/renderer.h"

namespace loopbench {

namespace palette {
inline constexpr Colour kBackground{255, 255, 255, 255};
inline constexpr Colour kWall{64, 64, 64, 255};
inline constexpr Colour kDoor{210, 180, 140, 255};
inline constexpr Colour kOdometry{158, 202, 225, 255};
inline constexpr Colour kLoopClosure{255, 127, 14, 255};
inline constexpr Colour kTruthTrajectory{152, 223, 138, 255};
inline constexpr Colour kTrajectory{31, 119, 180, 255};
inline constexpr Colour kEllipse{148, 103, 189, 255};
inline constexpr Colour kLandmarkTruth{44, 160, 44, 255};
inline constexpr Colour kLandmarkTruthLight{190, 228, 180, 255};  // the truth behind an optimum
inline constexpr Colour kLandmarkOptimum{23, 55, 148, 255};
inline constexpr Colour kLandmark{214, 39, 40, 255};
inline constexpr Colour kScaleBar{0, 0, 0, 255};
}  // namespace palette

struct MapScene {
  std::vector<Segment> walls;
  std::vector<Segment> doors;
  std::vector<Vector2> landmarks;        // estimates
  std::vector<Vector2> landmarks_truth;  // ground truth (any order; not matched to the estimates)
  // A reference the estimates are judged against (e.g. the optimum of the same data), drawn between the
  // truth and the estimates; when present, the truth is drawn lighter, as a backdrop.
  std::vector<Vector2> landmarks_optimum;
  std::vector<Vector2> trajectory;  // pose positions, in order
  std::vector<Vector2> truth_trajectory;
  std::vector<Segment> odometry_edges;
  std::vector<Segment> loop_closures;
  std::vector<CovarianceEllipse> ellipses;  // optional
  std::string caption;                      // drawn bottom right (cut to fit) and the "Caption" chunk
};

struct DrawMapOptions {
  int width = 1024;
  int height = 1024;
  int margin_px = 24;
  bool scale_bar = true;
  bool odometry_edges = true;
  bool loop_closures = true;
  double ellipse_sigma = 1.0;
  // Scales every line width and dot size (e.g. 2 for a 4096-pixel figure).
  float line_scale = 1.0f;
  // The world to fit into the image (margins added as for the scene's own bounds) instead of the scene's
  // bounds: the same for every frame of a video or every panel of a figure. What lies outside is clipped.
  std::optional<Bounds> content;
  // Text in the pixels (caption, scale-bar length, legend top right); off: a bare map.
  bool text = true;
  // More legend rows after the scene's elements (e.g. a growing map's current pose), drawn as swatches.
  std::vector<std::pair<std::string, Colour>> extra_legend;
};

// What DrawMap chose, for the PNG's text chunks.
struct MapLegend {
  Bounds world;                                           // shown by the whole image
  double metres_per_pixel = 0;                            // same along x and y
  double scale_bar_metres = 0;                            // 0 when not drawn
  std::map<std::string, std::string> TextChunks() const;  // "ScaleBar", "WorldBounds", "Legend"
};

// The bounding box of everything in the scene (empty when the scene is).
Bounds SceneBounds(const MapScene& scene);

// Begin, draw, Finish: the image of `scene` on `renderer`.
Image DrawMap(const MapScene& scene, Renderer& renderer, const DrawMapOptions& options = {},
              MapLegend* legend = nullptr);

// The scene of a problem's current estimate: trajectory = poses in id order, edges split by
// Problem2D::OdometryMask(), landmarks = point estimates. With `truth` (same ids, e.g. a simulator's
// truth.g2o), its poses and points become the true trajectory and landmark truth; ids missing from `truth`
// are skipped. No alignment is done: both are drawn in their own frames. The caption says what was drawn.
MapScene MapSceneFromProblem(const Problem2D& problem, const Problem2D* truth = nullptr);

}  // namespace loopbench
