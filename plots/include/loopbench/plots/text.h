#pragma once

// Text drawn into finished images: FreeType with Debian's DejaVu Sans (fonts-dejavu-core), rasterised on
// the CPU and alpha-blended, so it works under any Renderer back-end. FreeType lives in the module
// libloopbench_text.so, dlopen()ed on first use (from $LOOPBENCH_TEXT_MODULE, next to the executable, or
// the build tree), so programs that never draw text do not load it. Same FreeType and font: same pixels.

#include <string>
#include <string_view>

#include "loopbench/plots/renderer.h"

namespace loopbench {

struct TextStyle {
  double size_px = 14;  // em size
  Colour colour{0, 0, 0, 255};
};

// Inclusive pixel box; empty when x1 < x0.
struct PixelBox {
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
  bool empty() const { return x1 < x0 || y1 < y0; }
};

struct TextExtent {
  int advance = 0;  // pen advance, pixels
  int ascent = 0;   // the font's, above the baseline
  int descent = 0;  // the font's, below the baseline (positive)
  PixelBox ink;     // relative to the baseline's start
};

// The font file: $LOOPBENCH_FONT when set, else /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf.
std::string FontPath();

// `utf8` measured at `style`, not drawn. Throws RendererUnavailable when the module or font cannot be
// loaded (the message says what to install).
TextExtent MeasureText(std::string_view utf8, const TextStyle& style);

// Draws `utf8` with the left end of its baseline at pixel (x, baseline_y) (y down) over `image`, clipped
// to it. Returns the box of pixels inked (also those clipped away). Throws as MeasureText.
PixelBox DrawText(Image* image, std::string_view utf8, int x, int baseline_y, const TextStyle& style);

}  // namespace loopbench
