// libloopbench_text.so: text rasterised with FreeType on the CPU and alpha-blended into an RGBA image. The
// only code that links FreeType. Glyphs are hinted and antialiased (8-bit coverage), kerned when the font
// has a kerning table; same FreeType and font file, same pixels.

#include <ft2build.h>
#include FT_FREETYPE_H

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <string>

#include "text_module.h"

#define LOOPBENCH_EXPORT extern "C" __attribute__((visibility("default")))

namespace {

struct Fonts {
  std::mutex mutex;  // FreeType faces are not thread-safe
  FT_Library library = nullptr;
  std::map<std::string, FT_Face> faces;  // by path, kept until exit
};

Fonts& TheFonts() {
  static Fonts* fonts = new Fonts;
  return *fonts;
}

// The next code point of UTF-8 text at *i (advanced); invalid sequences give U+FFFD.
unsigned long NextCodePoint(const unsigned char* s, size_t n, size_t* i) {
  const unsigned char c = s[(*i)++];
  if (c < 0x80) return c;
  const int extra = c >= 0xf0 ? 3 : c >= 0xe0 ? 2 : c >= 0xc0 ? 1 : -1;
  if (extra < 0 || *i + extra > n) return 0xfffd;
  unsigned long cp = c & (0x3f >> extra);
  for (int k = 0; k < extra; ++k) {
    if ((s[*i] & 0xc0) != 0x80) return 0xfffd;
    cp = (cp << 6) | (s[(*i)++] & 0x3f);
  }
  return cp;
}

void Blend(const FT_Bitmap& bitmap, int left, int top, LoopbenchTextRequest* r) {
  for (unsigned row = 0; row < bitmap.rows; ++row) {
    const int y = top + static_cast<int>(row);
    for (unsigned col = 0; col < bitmap.width; ++col) {
      const unsigned coverage = bitmap.buffer[row * static_cast<unsigned>(bitmap.pitch) + col];
      if (coverage == 0) continue;
      const int x = left + static_cast<int>(col);
      r->ink_x0 = std::min(r->ink_x0, x), r->ink_x1 = std::max(r->ink_x1, x);
      r->ink_y0 = std::min(r->ink_y0, y), r->ink_y1 = std::max(r->ink_y1, y);
      if (r->image == nullptr || x < 0 || y < 0 || x >= r->width || y >= r->height) continue;
      unsigned char* p = r->image + (static_cast<size_t>(y) * r->width + x) * 4;
      const unsigned a = coverage * r->rgba[3];  // 0..255*255
      for (int k = 0; k < 3; ++k)
        p[k] = static_cast<unsigned char>((p[k] * (65025 - a) + r->rgba[k] * a + 32512) / 65025);
      p[3] = static_cast<unsigned char>(std::max<unsigned>(p[3], (a + 127) / 255));
    }
  }
}

int Fail(const std::string& message, char* error, size_t error_size) {
  if (error != nullptr && error_size > 0) std::snprintf(error, error_size, "%s", message.c_str());
  return 1;
}

int Draw(LoopbenchTextRequest* r, char* error, size_t error_size) {
  Fonts& fonts = TheFonts();
  std::lock_guard<std::mutex> lock(fonts.mutex);
  if (fonts.library == nullptr && FT_Init_FreeType(&fonts.library) != 0)
    return Fail("FreeType: cannot initialise", error, error_size);
  FT_Face& face = fonts.faces[r->font_path];
  if (face == nullptr && FT_New_Face(fonts.library, r->font_path, 0, &face) != 0) {
    face = nullptr;
    return Fail(std::string("cannot read the font ") + r->font_path +
                    " (Debian: apt-get install fonts-dejavu-core, or set LOOPBENCH_FONT)",
                error, error_size);
  }
  if (FT_Set_Char_Size(face, 0, static_cast<FT_F26Dot6>(std::lround(r->size_px * 64)), 72, 72) != 0)
    return Fail("FreeType: cannot set the size", error, error_size);
  r->ink_x0 = r->ink_y0 = 1 << 30;
  r->ink_x1 = r->ink_y1 = -(1 << 30);
  r->ascent = static_cast<int>((face->size->metrics.ascender + 63) / 64);
  r->descent = static_cast<int>((-face->size->metrics.descender + 63) / 64);
  const auto* s = reinterpret_cast<const unsigned char*>(r->utf8);
  long pen = static_cast<long>(r->x) * 64;  // 26.6
  FT_UInt previous = 0;
  for (size_t i = 0; i < r->length;) {
    const FT_UInt glyph = FT_Get_Char_Index(face, NextCodePoint(s, r->length, &i));
    if (previous != 0 && glyph != 0 && FT_HAS_KERNING(face)) {
      FT_Vector kern;
      if (FT_Get_Kerning(face, previous, glyph, FT_KERNING_DEFAULT, &kern) == 0) pen += kern.x;
    }
    if (FT_Load_Glyph(face, glyph, FT_LOAD_RENDER) != 0)
      return Fail("FreeType: cannot load a glyph", error, error_size);
    const FT_GlyphSlot g = face->glyph;
    Blend(g->bitmap, static_cast<int>((pen + 32) / 64) + g->bitmap_left, r->baseline_y - g->bitmap_top, r);
    pen += g->advance.x;
    previous = glyph;
  }
  r->advance = static_cast<int>((pen + 32) / 64) - r->x;
  if (r->ink_x1 < r->ink_x0) r->ink_x0 = r->ink_y0 = 0, r->ink_x1 = r->ink_y1 = -1;
  return 0;
}

}  // namespace

LOOPBENCH_EXPORT int loopbench_text_abi() { return kLoopbenchTextAbi; }

LOOPBENCH_EXPORT int loopbench_text_draw(LoopbenchTextRequest* request, char* error, size_t error_size) {
  try {
    if (request == nullptr || request->font_path == nullptr ||
        (request->length > 0 && request->utf8 == nullptr))
      return Fail("text: malformed request", error, error_size);
    return Draw(request, error, error_size);
  } catch (...) {
    return Fail("text: out of memory", error, error_size);
  }
}
