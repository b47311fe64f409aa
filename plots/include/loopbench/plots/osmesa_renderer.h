#pragma once

// Renderer on Mesa's off-screen OSMesa (llvmpipe, no X or DISPLAY needed); OSMesa was removed upstream in
// Mesa 25.1, which is why callers see only the Renderer interface (MakeRenderer). This class records; the GL
// part is the module libloopbench_osmesa.so, dlopen()ed by the first Finish or OsmesaVersion (from
// $LOOPBENCH_OSMESA_MODULE, next to the executable, or the build tree), so programs that never draw never
// load libOSMesa and LLVM. One context per process, made on first use and never destroyed; renderers are
// cheap. 2x2 supersampled (1x, aliased, above 8192 pixels). Sets LP_NUM_THREADS=1 when it is unset at the
// first context. Same input, same Mesa and LLVM build: same pixels. Built without OSMesa
// (-DLOOPBENCH_WITH_OSMESA=OFF), Finish throws. Details: docs/figures.md §The map renderer (OSMesa).

#include <string>
#include <vector>

#include "loopbench/plots/renderer.h"

namespace loopbench {

// Begin and the Draw calls only record; Finish draws, reads back and flips the rows under one process-wide
// mutex, so renderers may be used from several threads, one image at a time.
class OsmesaRenderer : public Renderer {
 public:
  OsmesaRenderer() = default;

  // Throws std::invalid_argument for a size outside 1..16384 (OSMESA_MAX_WIDTH).
  void Begin(int width, int height, const Bounds& world, Colour background) override;
  void DrawLines(std::span<const Segment> segments, Colour colour, float width_px) override;
  void DrawPoints(std::span<const Vector2> points, Colour colour, float size_px) override;
  // Throws RendererUnavailable when the module cannot be loaded (or the build has none), std::runtime_error
  // when no OSMesa context can be made or GL reports an error (the image is then lost), std::logic_error
  // without Begin.
  Image Finish() override;

 private:
  enum class Kind { kLines, kPoints };
  struct Batch {
    Kind kind;
    Colour colour;
    float size;
    std::vector<float> xy;  // pixel coordinates, y up
  };
  void ToPixels(const Vector2& p, std::vector<float>* xy) const;

  int width_ = 0, height_ = 0;
  Bounds world_;
  Colour background_;
  std::vector<Batch> batches_;
  bool begun_ = false;
};

// "4.5 (Compatibility Profile) Mesa 22.3.6 / llvmpipe (LLVM 15.0.6, 256 bits)"; loads the module and
// creates the context. Throws as Finish.
std::string OsmesaVersion();

}  // namespace loopbench
