#include "loopbench/plots/osmesa_renderer.h"

#include <dlfcn.h>

#include <memory>
#include <stdexcept>

#include "loopbench/module/module_loader.h"
#include "osmesa_module.h"

namespace loopbench {
namespace {

constexpr int kMaxSize = 16384;  // OSMESA_MAX_WIDTH / OSMESA_MAX_HEIGHT
constexpr const char* kModuleName = "libloopbench_osmesa.so";

struct Module {
  LoopbenchGlDrawFn draw = nullptr;
  LoopbenchGlVersionFn version = nullptr;
  std::string error;  // why it could not be loaded (then draw is null)
};

#if LOOPBENCH_WITH_OSMESA
Module Load() {
  Module m;
  void* handle = internal::LoadModule(kModuleName, "LOOPBENCH_OSMESA_MODULE", LOOPBENCH_OSMESA_MODULE_PATH,
                                      LOOPBENCH_GL_ABI_SYMBOL, kLoopbenchGlAbi, &m.error);
  if (handle == nullptr) return m;
  m.draw = reinterpret_cast<LoopbenchGlDrawFn>(dlsym(handle, LOOPBENCH_GL_DRAW_SYMBOL));
  m.version = reinterpret_cast<LoopbenchGlVersionFn>(dlsym(handle, LOOPBENCH_GL_VERSION_SYMBOL));
  if (m.draw == nullptr || m.version == nullptr)
    m.draw = nullptr, m.error = "OSMesa module: entry points missing";
  return m;
}
#endif

// The module, loaded once per process (thread-safe); throws RendererUnavailable when it cannot be.
const Module& TheModule() {
#if LOOPBENCH_WITH_OSMESA
  static const Module module = Load();
  if (module.draw == nullptr) throw RendererUnavailable(module.error);
  return module;
#else
  throw RendererUnavailable("built without OSMesa: rebuild with -DLOOPBENCH_WITH_OSMESA=ON");
#endif
}

}  // namespace

#if defined(__SANITIZE_ADDRESS__)
// Mesa 22.3's OSMesa never frees a few hundred bytes of per-buffer state, even after OSMesaDestroyContext
// (checked with a 20-line program). Tell LeakSanitizer, so that sanitizer runs of anything that renders
// (render_test, loopbench render) stay clean. Programs linking this library must not define their own.
extern "C" const char* __lsan_default_suppressions() { return "leak:libOSMesa.so\n"; }
#endif

void OsmesaRenderer::Begin(int width, int height, const Bounds& world, Colour background) {
  if (width < 1 || height < 1 || width > kMaxSize || height > kMaxSize)
    throw std::invalid_argument("image size " + std::to_string(width) + "x" + std::to_string(height) +
                                " outside 1..16384");
  width_ = width;
  height_ = height;
  world_ = world;
  background_ = background;
  batches_.clear();
  begun_ = true;
}

void OsmesaRenderer::ToPixels(const Vector2& p, std::vector<float>* xy) const {
  xy->push_back(static_cast<float>((p.x() - world_.min_x) / world_.width() * width_));
  xy->push_back(static_cast<float>((p.y() - world_.min_y) / world_.height() * height_));
}

void OsmesaRenderer::DrawLines(std::span<const Segment> segments, Colour colour, float width_px) {
  if (!begun_) throw std::logic_error("OsmesaRenderer: DrawLines before Begin");
  Batch batch{Kind::kLines, colour, width_px, {}};
  batch.xy.reserve(segments.size() * 4);
  for (const Segment& s : segments) {
    if (!s.a.allFinite() || !s.b.allFinite()) continue;
    ToPixels(s.a, &batch.xy);
    ToPixels(s.b, &batch.xy);
  }
  if (!batch.xy.empty()) batches_.push_back(std::move(batch));
}

void OsmesaRenderer::DrawPoints(std::span<const Vector2> points, Colour colour, float size_px) {
  if (!begun_) throw std::logic_error("OsmesaRenderer: DrawPoints before Begin");
  Batch batch{Kind::kPoints, colour, size_px, {}};
  batch.xy.reserve(points.size() * 2);
  for (const Vector2& p : points)
    if (p.allFinite()) ToPixels(p, &batch.xy);
  if (!batch.xy.empty()) batches_.push_back(std::move(batch));
}

Image OsmesaRenderer::Finish() {
  if (!begun_) throw std::logic_error("OsmesaRenderer: Finish before Begin");
  begun_ = false;
  const Module& module = TheModule();
  std::vector<LoopbenchGlBatch> batches;
  batches.reserve(batches_.size());
  for (const Batch& b : batches_) {
    batches.push_back({b.kind == Kind::kPoints ? kLoopbenchGlPoints : kLoopbenchGlLines,
                       {b.colour.r, b.colour.g, b.colour.b, b.colour.a},
                       b.size,
                       b.xy.data(),
                       b.xy.size() / 2});
  }
  Image image;
  image.width = width_;
  image.height = height_;
  image.rgba.resize(static_cast<size_t>(width_) * height_ * 4);
  const LoopbenchGlImage request{
      width_,         height_,        {background_.r, background_.g, background_.b, background_.a},
      batches.data(), batches.size(), image.rgba.data()};
  char error[256] = "";
  const int failed = module.draw(&request, error, sizeof error);
  batches_.clear();
  if (failed) throw std::runtime_error(error);
  return image;
}

std::unique_ptr<Renderer> MakeRenderer() {
  if (!HaveRenderer()) TheModule();  // throws the build's reason
  return std::make_unique<OsmesaRenderer>();
}

bool HaveRenderer() { return LOOPBENCH_WITH_OSMESA != 0; }

std::string RendererVersion() { return OsmesaVersion(); }

std::string OsmesaVersion() {
  const Module& module = TheModule();
  char version[256] = "", error[256] = "";
  if (module.version(version, sizeof version, error, sizeof error) != 0) throw std::runtime_error(error);
  return version;
}

}  // namespace loopbench
