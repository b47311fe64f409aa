#pragma once

// The C interface between loopbench::plots and its text module, libloopbench_text.so (FreeType), which
// text.cc dlopen()s on the first text drawn or measured. Plain C types only.

#include <stddef.h>

extern "C" {

enum { kLoopbenchTextAbi = 1 };

struct LoopbenchTextRequest {
  const char* font_path;  // a TrueType file
  const char* utf8;       // the text (invalid bytes draw U+FFFD)
  size_t length;
  double size_px;     // em size in pixels
  int x, baseline_y;  // where the baseline starts, in image pixels (y down)
  unsigned char rgba[4];
  unsigned char* image;  // rows top to bottom, RGBA; null: measure only
  int width, height;
  // Out: the pixel box inked (inclusive; x1 < x0 when nothing), the pen's advance and the font's ascent and
  // descent (both positive), in pixels.
  int ink_x0, ink_y0, ink_x1, ink_y1;
  int advance, ascent, descent;
};

typedef int (*LoopbenchTextAbiFn)(void);
// Returns 0 on success, else writes a NUL-terminated message into `error`.
typedef int (*LoopbenchTextDrawFn)(LoopbenchTextRequest* request, char* error, size_t error_size);
}

#define LOOPBENCH_TEXT_ABI_SYMBOL "loopbench_text_abi"
#define LOOPBENCH_TEXT_DRAW_SYMBOL "loopbench_text_draw"
