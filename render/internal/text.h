// Text with FreeType and a DejaVu Sans face (private to raven_render: the
// FreeType headers stay here). Glyphs are rendered anti-aliased (8-bit
// coverage) once per pixel size and code point, then cached per thread.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace raven::render::internal {

// One rasterised glyph: coverage 0..255, rows top to bottom.
struct GlyphBitmap {
  int left = 0, top = 0;    // offset of the bitmap from the pen position (top: above the baseline) [px]
  int width = 0, rows = 0;  // [px]
  int advance = 0;          // pen advance [px]
  std::vector<uint8_t> coverage;
};

// Metrics of the face at a pixel size [px].
struct FaceMetrics {
  int ascender = 0;     // baseline below the top of a line [px]
  int line_height = 0;  // baseline to baseline [px]
};

// The font file in use: $RAVEN_FONT if set, else the DejaVu Sans file found
// when raven was configured, else the first of the usual places that holds
// DejaVuSans.ttf. Throws std::runtime_error naming every path tried.
std::string FontFile();

// Code points of UTF-8 text (an invalid byte reads as U+FFFD).
std::vector<char32_t> DecodeUtf8(const std::string& s);

// The glyph of `c` at `px` (the em size); throws std::runtime_error if the
// font cannot be loaded.
const GlyphBitmap& Glyph(char32_t c, int px);
FaceMetrics Metrics(int px);

}  // namespace raven::render::internal
