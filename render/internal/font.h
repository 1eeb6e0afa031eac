// A tiny built-in 5x7 bitmap font (ASCII; lower case drawn as upper case),
// so overlays need no font files.
#pragma once

#include <cstdint>

namespace raven::render::internal {

constexpr int kGlyphW = 5, kGlyphH = 7;
// Rows top to bottom, bit 4 = leftmost pixel. Unknown characters give a box.
const uint8_t* Glyph(char c);

}  // namespace raven::render::internal
