// An RGBA8 image, rows top to bottom, and what is done to images after
// rendering: text and boxes for overlays, PNG files.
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
// Draws text with the built-in 5x7 font, each font pixel `scale` pixels,
// top-left corner at (x, y), with a one-pixel dark shadow. Returns the width.
int DrawText(Image& img, int x, int y, const std::string& text, int scale, const Rgb& colour);
// Width and height of text drawn at `scale` [px].
int TextWidth(const std::string& text, int scale);
inline int TextHeight(int scale) { return 7 * scale; }

// Writes a PNG (zlib level 0..9; 1 is fast). Throws std::runtime_error.
void WritePng(const std::string& path, const Image& img, int level = 1);
// Reads an RGBA PNG (for tests). Throws std::runtime_error.
Image ReadPng(const std::string& path);

}  // namespace raven::render
