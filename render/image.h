// An RGBA8 image, rows top to bottom, and what is done to images after
// rendering: text (FreeType) and boxes for overlays, PNG files.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "render/scene.h"

namespace raven::render {

struct Image {
  int width = 0, height = 0;
  std::vector<uint8_t> rgba;  // width * height * 4, top row first

  Image() = default;
  Image(int w, int h) : width(w), height(h), rgba(static_cast<size_t>(w) * h * 4, 0) {}
  const uint8_t* pixel(int x, int y) const { return &rgba[(static_cast<size_t>(y) * width + x) * 4]; }
  uint8_t* pixel(int x, int y) { return &rgba[(static_cast<size_t>(y) * width + x) * 4]; }
};

// Blends a filled rectangle (alpha 0..1) into the image, clipped.
void FillRect(Image& img, int x, int y, int w, int h, const Rgb& colour, float alpha = 1.0f);
// Text, drawn with FreeType from DejaVu Sans (render/internal/text.cpp),
// anti-aliased, UTF-8. `px` is the font's pixel size (its em); (x, y) is the
// top-left corner of the line box. With `shadow` a dark copy one pixel or so
// down and right keeps it readable on any background. Returns the width [px].
// Throws std::runtime_error if the font cannot be found or loaded.
int DrawText(Image& img, int x, int y, const std::string& text, int px, const Rgb& colour, bool shadow = true);
// Width of a line of text [px], and the height of a line (baseline to baseline) at `px`.
int TextWidth(const std::string& text, int px);
int TextHeight(int px);
// The font file text is drawn with (see internal/text.h: $RAVEN_FONT, the
// configured DejaVu Sans, the usual places); throws std::runtime_error
// naming the paths tried.
std::string FontFile();
// "" if text can be drawn (the font is found and loads), else one line saying why.
std::string CheckFont();

// Writes a PNG (zlib level 0..9; 1 is fast). Throws std::runtime_error.
void WritePng(const std::string& path, const Image& img, int level = 1);
// Reads an RGBA PNG (for tests). Throws std::runtime_error.
Image ReadPng(const std::string& path);

}  // namespace raven::render
