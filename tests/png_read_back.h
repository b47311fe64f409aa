#pragma once

// Reads a PNG back with libpng directly, not through the library under test: for the render and frame
// tests. RGBA rows top to bottom (8 bits; 16-bit images stripped, palettes and grey expanded, a missing
// alpha channel read as 255), and the text chunks (tEXt, zTXt and iTXt, the latter as UTF-8).

#include <png.h>

#include <cstdint>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

namespace loopbench::testing {

struct PngReadBack {
  bool ok = false;  // false when the file is missing or libpng rejects it
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba;
  std::map<std::string, std::string> text;
};

inline PngReadBack ReadPngBack(const std::string& path) {
  PngReadBack r;
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return r;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    std::fclose(f);
    return PngReadBack{};
  }
  png_init_io(png, f);
  png_read_png(png, info, PNG_TRANSFORM_EXPAND | PNG_TRANSFORM_STRIP_16, nullptr);
  r.width = static_cast<int>(png_get_image_width(png, info));
  r.height = static_cast<int>(png_get_image_height(png, info));
  const int channels = png_get_channels(png, info);
  png_bytepp rows = png_get_rows(png, info);
  for (int y = 0; y < r.height; ++y)
    for (int x = 0; x < r.width; ++x)
      for (int c = 0; c < 4; ++c) r.rgba.push_back(c < channels ? rows[y][x * channels + c] : 255);
  png_textp text = nullptr;
  const int n = png_get_text(png, info, &text, nullptr);
  for (int i = 0; i < n; ++i) {
    const size_t length =
        text[i].compression >= PNG_ITXT_COMPRESSION_NONE ? text[i].itxt_length : text[i].text_length;
    r.text[text[i].key] = std::string(text[i].text, length);
  }
  png_destroy_read_struct(&png, &info, nullptr);
  std::fclose(f);
  r.ok = true;
  return r;
}

}  // namespace loopbench::testing
