// libloopbench_osmesa.so: the GL half of OsmesaRenderer (see osmesa_renderer.h), the only code that links
// libOSMesa. It draws a recorded list of batches at 2x2 supersampling and box-filters it down.

#include "osmesa_module.h"

#include <GL/gl.h>
#include <GL/osmesa.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <vector>

#define LOOPBENCH_EXPORT extern "C" __attribute__((visibility("default")))

namespace {

constexpr int kMaxSize = 16384;  // OSMESA_MAX_WIDTH / OSMESA_MAX_HEIGHT

struct Context {
  OSMesaContext osmesa = nullptr;
  std::mutex mutex;                  // guards everything here
  std::vector<std::uint8_t> pixels;  // the OSMesa colour buffer, kept so that frames reuse its pages
};

// The process's one context, made on first use and kept until exit.
Context& TheContext() {
  static Context* context = [] {
    auto* c = new Context;
    setenv("LP_NUM_THREADS", "1", /*overwrite=*/0);  // see osmesa_renderer.h
    c->osmesa =
        OSMesaCreateContextExt(OSMESA_RGBA, /*depthBits=*/0, /*stencilBits=*/0, /*accumBits=*/0, nullptr);
    return c;
  }();
  if (context->osmesa == nullptr) throw std::runtime_error("OSMesa: cannot create an off-screen GL context");
  return *context;
}

// Locks the context and makes it current on a width x height buffer for the lifetime of this object;
// releases it afterwards so that another thread can take it.
class CurrentContext {
 public:
  CurrentContext(int width, int height) : context_(TheContext()), lock_(context_.mutex) {
    const size_t bytes = static_cast<size_t>(width) * height * 4;
    if (context_.pixels.size() < bytes) context_.pixels.resize(bytes);
    if (!OSMesaMakeCurrent(context_.osmesa, context_.pixels.data(), GL_UNSIGNED_BYTE, width, height))
      throw std::runtime_error("OSMesa: cannot make the context current");
  }
  ~CurrentContext() { OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0); }
  CurrentContext(const CurrentContext&) = delete;
  CurrentContext& operator=(const CurrentContext&) = delete;

  const std::uint8_t* pixels() const { return context_.pixels.data(); }

 private:
  Context& context_;
  std::lock_guard<std::mutex> lock_;
};

void CheckGl(const char* where) {
  const GLenum error = glGetError();
  if (error == GL_NO_ERROR) return;
  while (glGetError() != GL_NO_ERROR) {
  }
  char text[96];
  std::snprintf(text, sizeof text, "OpenGL error 0x%04x in %s", static_cast<unsigned>(error), where);
  throw std::runtime_error(text);
}

void DrawBatches(const LoopbenchGlImage& image, int f) {
  const int w = f * image.width, h = f * image.height;
  glViewport(0, 0, w, h);
  glMatrixMode(GL_PROJECTION);
  glLoadIdentity();
  glOrtho(0, image.width, 0, image.height, -1, 1);  // batches hold output-pixel coordinates
  glMatrixMode(GL_MODELVIEW);
  glLoadIdentity();
  glDisable(GL_DEPTH_TEST);
  glEnable(GL_POINT_SMOOTH);  // round dots
  glEnable(GL_BLEND);         // for the dots' smooth edges and colours with alpha < 255
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  const unsigned char* bg = image.background;
  glClearColor(bg[0] / 255.0f, bg[1] / 255.0f, bg[2] / 255.0f, bg[3] / 255.0f);
  glClear(GL_COLOR_BUFFER_BIT);
  glEnableClientState(GL_VERTEX_ARRAY);
  for (size_t i = 0; i < image.num_batches; ++i) {
    const LoopbenchGlBatch& batch = image.batches[i];
    glColor4ub(batch.rgba[0], batch.rgba[1], batch.rgba[2], batch.rgba[3]);
    glVertexPointer(2, GL_FLOAT, 0, batch.xy);
    const auto count = static_cast<GLsizei>(batch.vertices);
    if (batch.kind == kLoopbenchGlLines) {
      glLineWidth(batch.size * static_cast<float>(f));
      glDrawArrays(GL_LINES, 0, count);
    } else {
      glPointSize(batch.size * static_cast<float>(f));
      glDrawArrays(GL_POINTS, 0, count);
    }
  }
  glDisableClientState(GL_VERTEX_ARRAY);
  glFinish();
  CheckGl("drawing");
}

// Rows of the OSMesa buffer are bottom-up (OSMESA_Y_UP); the image's are top-down. Averages each f x f
// block (rounding to nearest).
void ReadBack(const std::uint8_t* pixels, int f, const LoopbenchGlImage& image) {
  GLint y_up = 1;
  OSMesaGetIntegerv(OSMESA_Y_UP, &y_up);
  const int width = image.width, height = image.height;
  const size_t out_row = static_cast<size_t>(width) * 4, in_row = static_cast<size_t>(f * width) * 4;
  for (int y = 0; y < height; ++y) {
    const int block = y_up ? height - 1 - y : y;
    std::uint8_t* out = image.rgba + y * out_row;
    const std::uint8_t* a = pixels + static_cast<size_t>(block) * f * in_row;
    if (f == 1) {
      std::memcpy(out, a, out_row);
      continue;
    }
    const std::uint8_t* b = a + in_row;
    for (size_t x = 0; x < out_row; ++x) {
      const size_t i = (x >> 2) * 8 + (x & 3);
      out[x] = static_cast<std::uint8_t>((a[i] + a[i + 4] + b[i] + b[i + 4] + 2) >> 2);
    }
  }
}

int Fail(const char* message, char* error, size_t error_size) {
  if (error != nullptr && error_size > 0) std::snprintf(error, error_size, "%s", message);
  return 1;
}

}  // namespace

LOOPBENCH_EXPORT int loopbench_osmesa_abi() { return kLoopbenchGlAbi; }

LOOPBENCH_EXPORT int loopbench_osmesa_draw(const LoopbenchGlImage* image, char* error, size_t error_size) {
  try {
    if (image == nullptr || image->width < 1 || image->height < 1 || image->width > kMaxSize ||
        image->height > kMaxSize || image->rgba == nullptr)
      return Fail("OSMesa: malformed image request", error, error_size);
    // Supersampling factor: 2 when the doubled size fits OSMesa's limit.
    const int f = 2 * image->width <= kMaxSize && 2 * image->height <= kMaxSize ? 2 : 1;
    CurrentContext current(f * image->width, f * image->height);
    DrawBatches(*image, f);
    ReadBack(current.pixels(), f, *image);
    return 0;
  } catch (const std::exception& e) {
    return Fail(e.what(), error, error_size);
  } catch (...) {
    return Fail("OSMesa: unknown error", error, error_size);
  }
}

LOOPBENCH_EXPORT int loopbench_osmesa_version(char* version, size_t version_size, char* error,
                                              size_t error_size) {
  try {
    CurrentContext current(1, 1);
    auto text = [](GLenum name) {
      const auto* s = reinterpret_cast<const char*>(glGetString(name));
      return s ? s : "?";
    };
    std::snprintf(version, version_size, "%s / %s", text(GL_VERSION), text(GL_RENDERER));
    return 0;
  } catch (const std::exception& e) {
    return Fail(e.what(), error, error_size);
  }
}
