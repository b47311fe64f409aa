#pragma once

// The C interface between loopbench::plots and its OSMesa back-end, libloopbench_osmesa.so, a module that
// OsmesaRenderer dlopen()s on its first image so that programs which never draw do not load libOSMesa and
// LLVM. Plain C types only: no C++ object, allocation or exception crosses the boundary.

#include <stddef.h>

extern "C" {

enum { kLoopbenchGlAbi = 1, kLoopbenchGlLines = 0, kLoopbenchGlPoints = 1 };

struct LoopbenchGlBatch {
  int kind;               // kLoopbenchGlLines (pairs of vertices) or kLoopbenchGlPoints
  unsigned char rgba[4];  // colour
  float size;             // line width or dot diameter, output pixels
  const float* xy;        // output-pixel coordinates, y up, two floats per vertex
  size_t vertices;
};

struct LoopbenchGlImage {
  int width, height;  // 1..16384
  unsigned char background[4];
  const LoopbenchGlBatch* batches;  // drawn in order
  size_t num_batches;
  unsigned char* rgba;  // out: width * height * 4 bytes, rows top to bottom
};

// Entry points, looked up by these names. Each returns 0 on success, else writes a NUL-terminated message
// of at most error_size bytes into `error`.
typedef int (*LoopbenchGlAbiFn)(void);  // returns kLoopbenchGlAbi
typedef int (*LoopbenchGlDrawFn)(const LoopbenchGlImage* image, char* error, size_t error_size);
typedef int (*LoopbenchGlVersionFn)(char* version, size_t version_size, char* error, size_t error_size);
}

#define LOOPBENCH_GL_ABI_SYMBOL "loopbench_osmesa_abi"
#define LOOPBENCH_GL_DRAW_SYMBOL "loopbench_osmesa_draw"
#define LOOPBENCH_GL_VERSION_SYMBOL "loopbench_osmesa_version"
