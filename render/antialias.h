// Anti-aliasing of the rendered frames: the modes `raven render --aa` offers
// and the post-process edge filter (FXAA-style) that smooths polygon edges
// of a frame rendered with one sample per pixel, at a fraction of what 4x
// multisampling costs llvmpipe. Also the measure the modes are judged by:
// the error on edges against a supersampled reference.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "render/image.h"

namespace raven::render {

enum class AntiAliasing {
  kOff,   // one sample per pixel; lines drawn smooth (GL_LINE_SMOOTH)
  kFxaa,  // as kOff, then the edge filter below on the 3-D scene (before the overlay text)
  kMsaa,  // multisampling (RendererOptions::samples; llvmpipe gives 4)
};

// Parses an --aa value: "off", "fxaa", "msaa" (4 samples) or "msaaN" with N
// = 2, 4, 8 or 16 (the driver may give fewer; llvmpipe gives 4 for any).
// Returns "" and sets *mode (and *samples for msaa), or one line saying
// what is accepted, without the option's name.
std::string ParseAntiAliasing(const std::string& text, AntiAliasing* mode, int* samples);
// "off", "fxaa", "msaa4", ...
std::string AntiAliasingName(AntiAliasing mode, int samples);

// The edge filter. Reads an RGBA8 frame at `src` (row r at src + r *
// src_stride bytes; a negative stride reads a bottom-up GL buffer top
// down) and writes the filtered frame, alpha 255, to `dst` (rows
// `dst_stride` bytes apart, top row first). Pixels whose neighbourhood has
// no contrast are copied unchanged; on an edge the pixel is blended with
// its neighbour across the edge by the share of it the edge covers,
// estimated from how far the pixel lies from the two ends of the edge's
// run of pixels (and, for details smaller than a pixel, from the
// neighbourhood's average). The work is split by rows over `threads`
// threads (1 = the calling thread only). With `alpha_ids` the source's
// alpha says which surface each pixel shows (the renderer writes it) and
// only pixels beside one showing another surface are filtered: outlines,
// not lines drawn smooth already. src and dst must not overlap.
void FxaaFilter(const uint8_t* src, std::ptrdiff_t src_stride, uint8_t* dst, std::ptrdiff_t dst_stride, int width,
                int height, int threads = 1, bool alpha_ids = false);
// The same on an Image (top row first), returning the filtered copy.
Image Fxaa(const Image& img, int threads = 1, bool alpha_ids = false);

// The mean of each `factor` x `factor` block (a supersampled frame brought
// to the output size). width and height must be multiples of factor.
Image Downsample(const Image& img, int factor);

// How far `img` is from `reference` (same size) on edges: the mean absolute
// difference of R, G and B [0..255] over the pixels where the reference
// has an edge (a neighbour differing by more than `edge_step` in a
// channel); also the share of pixels that are edge pixels.
struct EdgeError {
  double mean_abs = 0.0;      // over edge pixels [0..255]
  double mean_abs_all = 0.0;  // over every pixel [0..255]
  double edge_share = 0.0;    // edge pixels / pixels
  long long edge_pixels = 0;
};
EdgeError EdgeErrorAgainst(const Image& reference, const Image& img, int edge_step = 24);

}  // namespace raven::render
