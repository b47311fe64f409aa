#pragma once

// The drawing interface behind every map image: a back-end (OsmesaRenderer today; an EGL or CPU one later,
// since OSMesa left Mesa in 25.1) draws world-space lines, points and covariance ellipses into an RGBA image.
//
// Back-ends draw no text: DrawMap (scene.h) draws the caption, the scale bar's length and the legend with
// FreeType on the CPU into the finished image (text.h), and also stores them in the PNG's text chunks
// ("Caption", "ScaleBar", "Legend"; see png.h).
//
// Coordinates: world x to the right, world y up. Begin() maps the world bounds onto the whole image, so
// pass bounds with the image's aspect ratio (FitBounds) for an undistorted map. Widths and sizes are in
// pixels. Later draws cover earlier ones.

#include <cstdint>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "loopbench/geometry/se2.h"
#include "loopbench/geometry/segment.h"

namespace loopbench {

struct Colour {
  std::uint8_t r = 0, g = 0, b = 0, a = 255;
  friend bool operator==(const Colour&, const Colour&) = default;
};

// A 2-D Gaussian's covariance, drawn as the ellipse {x : (x-c)^T cov^-1 (x-c) = sigma^2}.
struct CovarianceEllipse {
  Vector2 centre = Vector2::Zero();
  Matrix2 covariance = Matrix2::Identity();
};

// An axis-aligned world rectangle.
struct Bounds {
  double min_x = 0, min_y = 0, max_x = 1, max_y = 1;

  double width() const { return max_x - min_x; }
  double height() const { return max_y - min_y; }
  bool empty() const { return !(max_x >= min_x && max_y >= min_y); }
  void Extend(const Vector2& p);
};

// Bounds around `content` with the aspect ratio of a width x height image, centred, with `margin_px`
// pixels of space on every side. A degenerate (single-point or empty) content gets a 1 m wide window.
Bounds FitBounds(Bounds content, int width, int height, int margin_px);

// RGBA, 8 bits per channel, rows from top to bottom (row 0 is the top of the map).
struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgba;  // width * height * 4

  Colour at(int x, int y) const {
    const std::uint8_t* p = &rgba[(static_cast<size_t>(y) * width + x) * 4];
    return {p[0], p[1], p[2], p[3]};
  }
};

class Renderer {
 public:
  virtual ~Renderer() = default;

  // Starts a width x height image cleared to `background`, showing `world`.
  virtual void Begin(int width, int height, const Bounds& world, Colour background) = 0;
  virtual void DrawLines(std::span<const Segment> segments, Colour colour, float width_px) = 0;
  // Round dots of diameter size_px.
  virtual void DrawPoints(std::span<const Vector2> points, Colour colour, float size_px) = 0;
  // Outlines at `sigma` standard deviations. Optional for back-ends: the default tessellates each ellipse
  // into 48 segments and calls DrawLines.
  virtual void DrawEllipses(std::span<const CovarianceEllipse> ellipses, Colour colour, float width_px,
                            double sigma = 1.0);
  // Ends the image and returns it.
  virtual Image Finish() = 0;
};

// This build cannot draw: it was configured with -DLOOPBENCH_WITH_OSMESA=OFF, or the back-end's module
// cannot be loaded. what() says which, and what to do.
class RendererUnavailable : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The build's back-end (OsmesaRenderer), which loads libOSMesa on its first image, not before. Throws
// RendererUnavailable in a build without OSMesa ("built without OSMesa: rebuild with
// -DLOOPBENCH_WITH_OSMESA=ON").
std::unique_ptr<Renderer> MakeRenderer();
// False when MakeRenderer would throw because the build has no back-end (tests skip on it). True does not
// load anything yet: the module may still be missing at the first image.
bool HaveRenderer();
// The back-end's name and version for PNG "Renderer" chunks (OsmesaVersion()); loads it. Throws as
// OsmesaRenderer::Finish.
std::string RendererVersion();

}  // namespace loopbench
