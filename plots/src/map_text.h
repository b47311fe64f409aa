#pragma once

// DrawMap's text, drawn on the CPU into the finished image (scene.cc calls it after Finish).

#include "loopbench/plots/renderer.h"
#include "loopbench/plots/scene.h"

namespace loopbench::internal {

// Where DrawMap put the scale bar, in image pixels (y down); length 0 when not drawn.
struct ScaleBarPixels {
  double x0 = 0, y = 0, length = 0;
  double metres = 0;
};

// Draws the legend (top right; left out when it would cover over 40 % of the width or height), the scale
// bar's length (right of the bar) and the caption (bottom right, cut to fit) over `image`, each on a
// translucent background patch.
void DrawMapText(const MapScene& scene, const DrawMapOptions& options, const ScaleBarPixels& bar,
                 Image* image);

}  // namespace loopbench::internal
