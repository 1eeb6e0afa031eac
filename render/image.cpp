#include "render/image.h"

#include <png.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

#include "engine/log.h"
#include "render/internal/text.h"

namespace raven::render {

void FillRect(Image& img, int x, int y, int w, int h, const Rgb& colour, float alpha) {
  const int x0 = std::max(0, x), y0 = std::max(0, y);
  const int x1 = std::min(img.width, x + w), y1 = std::min(img.height, y + h);
  // Integer blending: overlays are drawn every frame.
  const int a = static_cast<int>(std::clamp(alpha, 0.0f, 1.0f) * 256.0f + 0.5f);
  int c[3];
  for (int k = 0; k < 3; ++k) c[k] = static_cast<int>(std::clamp(colour[k], 0.0f, 1.0f) * 255.0f + 0.5f);
  for (int yy = y0; yy < y1; ++yy) {
    uint8_t* p = img.pixel(x0, yy);
    for (int xx = x0; xx < x1; ++xx, p += 4) {
      for (int k = 0; k < 3; ++k) p[k] = static_cast<uint8_t>(p[k] + (((c[k] - p[k]) * a) >> 8));
      p[3] = 255;
    }
  }
}

int TextWidth(const std::string& text, int px) {
  int w = 0;
  for (const char32_t c : internal::DecodeUtf8(text)) w += internal::Glyph(c, px).advance;
  return w;
}

int TextHeight(int px) { return internal::Metrics(px).line_height; }

std::string FontFile() { return internal::FontFile(); }

std::string CheckFont() {
  try {
    internal::Metrics(12);
    return "";
  } catch (const std::exception& e) {
    return e.what();
  }
}

// Blends the glyphs' coverage (times `opacity`, 0..256) in `colour` into the image.
static void DrawGlyphs(Image& img, int x, int baseline, const std::vector<char32_t>& text, int px, const int c[3],
                       int opacity) {
  int pen = x;
  for (const char32_t ch : text) {
    const internal::GlyphBitmap& g = internal::Glyph(ch, px);
    const int gx = pen + g.left, gy = baseline - g.top;
    for (int r = 0; r < g.rows; ++r) {
      const int yy = gy + r;
      if (yy < 0 || yy >= img.height) continue;
      for (int col = 0; col < g.width; ++col) {
        const int xx = gx + col;
        if (xx < 0 || xx >= img.width) continue;
        const int a = (g.coverage[static_cast<size_t>(r) * g.width + col] * opacity) >> 8;
        if (a == 0) continue;
        uint8_t* p = img.pixel(xx, yy);
        for (int k = 0; k < 3; ++k) p[k] = static_cast<uint8_t>(p[k] + (((c[k] - p[k]) * a + 127) / 255));
        p[3] = 255;
      }
    }
    pen += g.advance;
  }
}

int DrawText(Image& img, int x, int y, const std::string& text, int px, const Rgb& colour, bool shadow) {
  const std::vector<char32_t> cps = internal::DecodeUtf8(text);
  const int baseline = y + internal::Metrics(px).ascender;
  if (shadow) {
    const int dark[3] = {0, 0, 0};
    const int s = std::max(1, px / 14);
    DrawGlyphs(img, x + s, baseline + s, cps, px, dark, 200);
  }
  int c[3];
  for (int k = 0; k < 3; ++k) c[k] = static_cast<int>(std::clamp(colour[k], 0.0f, 1.0f) * 255.0f + 0.5f);
  DrawGlyphs(img, x, baseline, cps, px, c, 256);
  return TextWidth(text, px);
}

namespace {

// libpng's output: appended to a string, written to the file when complete.
void AppendPng(png_structp png, png_bytep data, png_size_t n) {
  static_cast<std::string*>(png_get_io_ptr(png))->append(reinterpret_cast<const char*>(data), n);
}
void NoFlush(png_structp) {}

}  // namespace

void WritePng(const std::string& path, const Image& img, int level) {
  std::string bytes;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_write_struct(&png, &info);
    throw std::runtime_error("libpng: out of memory");
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw std::runtime_error("libpng: error writing " + path);
  }
  png_set_write_fn(png, &bytes, &AppendPng, &NoFlush);
  png_set_compression_level(png, std::clamp(level, 0, 9));
  png_set_filter(png, 0, level <= 1 ? PNG_FILTER_SUB : PNG_ALL_FILTERS);
  png_set_IHDR(png, info, img.width, img.height, 8, PNG_COLOR_TYPE_RGBA, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < img.height; ++y) png_write_row(png, const_cast<uint8_t*>(img.pixel(0, y)));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  engine::WriteTextAtomic(path, bytes);  // write-then-rename, every write checked
}

Image ReadPng(const std::string& path) {
  png_image im{};
  im.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&im, path.c_str())) throw std::runtime_error("cannot read PNG " + path);
  im.format = PNG_FORMAT_RGBA;
  Image out(static_cast<int>(im.width), static_cast<int>(im.height));
  if (!png_image_finish_read(&im, nullptr, out.rgba.data(), 0, nullptr)) {
    png_image_free(&im);
    throw std::runtime_error("cannot decode PNG " + path);
  }
  return out;
}

}  // namespace raven::render
