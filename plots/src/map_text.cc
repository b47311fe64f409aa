#include "map_text.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "loopbench/plots/text.h"

namespace loopbench::internal {
namespace {

constexpr Colour kPatch{255, 255, 255, 200};  // behind text, so it reads over the map

// Alpha-blends `colour` over the pixels of `box`, clipped to the image.
void FillBox(Image* image, PixelBox box, Colour colour) {
  box.x0 = std::max(box.x0, 0), box.y0 = std::max(box.y0, 0);
  box.x1 = std::min(box.x1, image->width - 1), box.y1 = std::min(box.y1, image->height - 1);
  const unsigned a = colour.a;
  const std::uint8_t rgb[3] = {colour.r, colour.g, colour.b};
  for (int y = box.y0; y <= box.y1; ++y)
    for (int x = box.x0; x <= box.x1; ++x) {
      std::uint8_t* p = &image->rgba[(static_cast<size_t>(y) * image->width + x) * 4];
      for (int k = 0; k < 3; ++k)
        p[k] = static_cast<std::uint8_t>((p[k] * (255 - a) + rgb[k] * a + 127) / 255);
      p[3] = std::max<std::uint8_t>(p[3], colour.a);
    }
}

std::string Metres(double m) {
  char text[32];
  if (m >= 1000)
    std::snprintf(text, sizeof text, "%g km", m / 1000);
  else if (m >= 1)
    std::snprintf(text, sizeof text, "%g m", m);
  else
    std::snprintf(text, sizeof text, "%g cm", m * 100);
  return text;
}

// `text` cut to at most `width` pixels, with "..." when cut (at a UTF-8 character boundary).
std::string Fit(const std::string& text, int width, const TextStyle& style) {
  if (MeasureText(text, style).advance <= width) return text;
  std::vector<size_t> ends;  // byte lengths of the prefixes that end on a character boundary
  for (size_t i = 1; i < text.size(); ++i)
    if ((static_cast<unsigned char>(text[i]) & 0xc0) != 0x80) ends.push_back(i);
  size_t lo = 0, hi = ends.size();  // the longest fitting prefix is among the first `lo` ... `hi`
  while (lo < hi) {
    const size_t mid = (lo + hi + 1) / 2;
    if (MeasureText(text.substr(0, ends[mid - 1]) + "...", style).advance <= width)
      lo = mid;
    else
      hi = mid - 1;
  }
  return lo == 0 ? "" : text.substr(0, ends[lo - 1]) + "...";
}

struct Row {
  std::string name;
  Colour colour;
  bool dot;  // a dot swatch, else a line
};

std::vector<Row> LegendRows(const MapScene& s, const DrawMapOptions& o) {
  std::vector<Row> rows;
  auto add = [&rows](bool present, const char* name, Colour c, bool dot) {
    if (present) rows.push_back({name, c, dot});
  };
  add(!s.walls.empty(), "walls", palette::kWall, false);
  add(!s.doors.empty(), "doors", palette::kDoor, false);
  add(o.odometry_edges && !s.odometry_edges.empty(), "odometry edges", palette::kOdometry, false);
  add(o.loop_closures && !s.loop_closures.empty(), "loop closures", palette::kLoopClosure, false);
  add(s.truth_trajectory.size() > 1, "true trajectory", palette::kTruthTrajectory, false);
  add(s.trajectory.size() > 1, "trajectory", palette::kTrajectory, false);
  add(!s.ellipses.empty(), "covariance ellipses", palette::kEllipse, false);
  const bool optimum = !s.landmarks_optimum.empty();
  add(!s.landmarks_truth.empty(), "landmark truth",
      optimum ? palette::kLandmarkTruthLight : palette::kLandmarkTruth, true);
  add(optimum, "landmark optimum", palette::kLandmarkOptimum, true);
  add(!s.landmarks.empty(), "landmark estimates", palette::kLandmark, true);
  for (const auto& [name, colour] : o.extra_legend) rows.push_back({name, colour, true});
  return rows;
}

void DrawLegend(const std::vector<Row>& rows, const TextStyle& style, int right, int top, Image* image) {
  if (rows.empty()) return;
  const TextExtent m = MeasureText("Mg", style);
  const int line = m.ascent + m.descent + 2, swatch = std::max(8, static_cast<int>(style.size_px));
  int width = 0;
  for (const Row& r : rows) width = std::max(width, MeasureText(r.name, style).advance);
  const int pad = 4, x0 = right - (pad + swatch + pad + width + pad);
  const int bottom = top + pad + line * static_cast<int>(rows.size()) + pad;
  // A legend that would cover much of a small image (a thumbnail frame) is left out; the chunk has it.
  if (5 * (right - x0) > 2 * image->width || 5 * (bottom - top) > 2 * image->height) return;
  FillBox(image, {x0, top, right, bottom}, kPatch);
  for (size_t i = 0; i < rows.size(); ++i) {
    const int baseline = top + pad + line * static_cast<int>(i) + m.ascent;
    const int mid = baseline - m.ascent / 3;
    const int half = rows[i].dot ? swatch / 3 : 1;
    FillBox(image, {x0 + pad, mid - half, x0 + pad + (rows[i].dot ? 2 * half : swatch), mid + half},
            rows[i].colour);
    DrawText(image, rows[i].name, x0 + pad + swatch + pad, baseline, style);
  }
}

// Draws `text` with a patch behind it; returns its ink box.
PixelBox Label(Image* image, const std::string& text, int x, int baseline, const TextStyle& style) {
  const TextExtent e = MeasureText(text, style);
  FillBox(image, {x - 2, baseline - e.ascent, x + e.advance + 2, baseline + e.descent}, kPatch);
  return DrawText(image, text, x, baseline, style);
}

}  // namespace

void DrawMapText(const MapScene& scene, const DrawMapOptions& o, const ScaleBarPixels& bar, Image* image) {
  const TextStyle style{std::max(9.0, 13.0 * o.line_scale), palette::kScaleBar};
  const TextStyle small{std::max(8.0, 11.0 * o.line_scale), palette::kScaleBar};
  const int pad = std::max(4, o.margin_px / 4);
  const TextExtent m = MeasureText("Mg", style);
  const int baseline = image->height - pad - m.descent;  // bottom row of text
  int left = pad;
  if (bar.length > 0) {
    const std::string length = Metres(bar.metres);
    const int x = static_cast<int>(std::lround(bar.x0 + bar.length)) + 6;
    const int y = static_cast<int>(std::lround(bar.y)) + m.ascent / 2 - 1;
    left = Label(image, length, x, y, style).x1 + 12;
  }
  if (!scene.caption.empty()) {
    const std::string caption = Fit(scene.caption, image->width - pad - left, style);
    const int x = image->width - pad - MeasureText(caption, style).advance;
    if (!caption.empty()) Label(image, caption, std::max(x, left), baseline, style);
  }
  DrawLegend(LegendRows(scene, o), small, image->width - pad, std::max(pad, o.margin_px), image);
}

}  // namespace loopbench::internal
