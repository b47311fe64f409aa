#include "loopbench/plots/text.h"

#include <dlfcn.h>

#include <cstdlib>

#include "loopbench/module/module_loader.h"
#include "text_module.h"

namespace loopbench {
namespace {

struct Module {
  LoopbenchTextDrawFn draw = nullptr;
  std::string error;
};

const Module& TheModule() {
  static const Module module = [] {
    Module m;
    void* handle =
        internal::LoadModule("libloopbench_text.so", "LOOPBENCH_TEXT_MODULE", LOOPBENCH_TEXT_MODULE_PATH,
                             LOOPBENCH_TEXT_ABI_SYMBOL, kLoopbenchTextAbi, &m.error);
    if (handle != nullptr)
      m.draw = reinterpret_cast<LoopbenchTextDrawFn>(dlsym(handle, LOOPBENCH_TEXT_DRAW_SYMBOL));
    if (handle != nullptr && m.draw == nullptr) m.error = "text module: entry point missing";
    return m;
  }();
  if (module.draw == nullptr) throw RendererUnavailable(module.error);
  return module;
}

LoopbenchTextRequest Run(Image* image, std::string_view utf8, int x, int baseline_y, const TextStyle& style) {
  const Module& module = TheModule();
  const std::string font = FontPath();
  LoopbenchTextRequest r{};
  r.font_path = font.c_str();
  r.utf8 = utf8.data();
  r.length = utf8.size();
  r.size_px = style.size_px;
  r.x = x;
  r.baseline_y = baseline_y;
  r.rgba[0] = style.colour.r, r.rgba[1] = style.colour.g, r.rgba[2] = style.colour.b,
  r.rgba[3] = style.colour.a;
  if (image != nullptr) r.image = image->rgba.data(), r.width = image->width, r.height = image->height;
  char error[512] = "";
  if (module.draw(&r, error, sizeof error) != 0) throw RendererUnavailable(error);
  return r;
}

}  // namespace

std::string FontPath() {
  const char* env = std::getenv("LOOPBENCH_FONT");
  return env != nullptr && *env != '\0' ? env : "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
}

TextExtent MeasureText(std::string_view utf8, const TextStyle& style) {
  const LoopbenchTextRequest r = Run(nullptr, utf8, 0, 0, style);
  return {r.advance, r.ascent, r.descent, {r.ink_x0, r.ink_y0, r.ink_x1, r.ink_y1}};
}

PixelBox DrawText(Image* image, std::string_view utf8, int x, int baseline_y, const TextStyle& style) {
  const LoopbenchTextRequest r = Run(image, utf8, x, baseline_y, style);
  return {r.ink_x0, r.ink_y0, r.ink_x1, r.ink_y1};
}

}  // namespace loopbench
