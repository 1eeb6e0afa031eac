#include "render/antialias.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <thread>
#include <vector>

namespace raven::render {

std::string ParseAntiAliasing(const std::string& text, AntiAliasing* mode, int* samples) {
  if (text == "off") {
    *mode = AntiAliasing::kOff;
    return "";
  }
  if (text == "fxaa") {
    *mode = AntiAliasing::kFxaa;
    return "";
  }
  if (text == "msaa" || text == "msaa2" || text == "msaa4" || text == "msaa8" || text == "msaa16") {
    *mode = AntiAliasing::kMsaa;
    *samples = text == "msaa" ? 4 : std::atoi(text.c_str() + 4);
    return "";
  }
  return "must be off, fxaa, msaa4 (or msaa2, msaa8, msaa16: llvmpipe gives 4 samples for any), got '" + text + "'";
}

std::string AntiAliasingName(AntiAliasing mode, int samples) {
  switch (mode) {
    case AntiAliasing::kOff:
      return "off";
    case AntiAliasing::kFxaa:
      return "fxaa";
    case AntiAliasing::kMsaa:
      return "msaa" + std::to_string(samples);
  }
  return "?";
}

namespace {

// Tuning of the edge filter (channel values 0..255).
constexpr int kEdgeMin = 8;        // contrast below which a pixel is left alone
constexpr int kEdgeRel = 32;       // ... or below this share (/256) of the brightest neighbour
constexpr float kSubpixel = 0.5f;  // how much a detail smaller than a pixel is smoothed, 0..1
// Steps of the search along an edge for its ends [px]: ends up to 25 px away.
constexpr int kSearch[] = {1, 1, 1, 1, 1, 2, 2, 2, 2, 4, 8};

struct Frame {
  const uint8_t* src;
  std::ptrdiff_t src_stride;
  uint8_t* dst;
  std::ptrdiff_t dst_stride;
  int w, h;
  bool ids;  // alpha holds surface ids

  const uint8_t* at(int x, int y) const { return src + y * src_stride + 4 * static_cast<std::ptrdiff_t>(x); }
  // Channel c at (x, y), clamped to the frame.
  float v(int x, int y, int c) const { return at(std::clamp(x, 0, w - 1), std::clamp(y, 0, h - 1))[c]; }
};

// One pixel that may lie on an edge: blended with its neighbour across the
// edge. The edge is traced in the channel (R, G or B) that varies most
// around the pixel, so that an edge between colours of equal brightness
// (a red rotor on the grey floor) is found as well as a light-dark one.
void FilterPixel(const Frame& f, int x, int y, uint8_t* out) {
  int ch = 0, best = -1, hi_best = 0;
  for (int c = 0; c < 3; ++c) {
    const int a = f.at(x, y)[c], n = f.at(x, y - 1)[c], s = f.at(x, y + 1)[c], w = f.at(x - 1, y)[c],
              e = f.at(x + 1, y)[c];
    const int hi = std::max({a, n, s, w, e}), lo = std::min({a, n, s, w, e});
    if (hi - lo > best) {
      best = hi - lo;
      hi_best = hi;
      ch = c;
    }
  }
  if (best < std::max(kEdgeMin, (hi_best * kEdgeRel) >> 8)) return;
  auto l = [&](int px, int py) { return f.v(px, py, ch); };
  const float m = l(x, y), n = l(x, y - 1), s = l(x, y + 1), w = l(x - 1, y), e = l(x + 1, y);
  const float nw = l(x - 1, y - 1), ne = l(x + 1, y - 1), sw = l(x - 1, y + 1), se = l(x + 1, y + 1);
  const float range = static_cast<float>(best);

  // A detail smaller than a pixel: how far the pixel stands out from its neighbourhood.
  const float avg = (2.0f * (n + s + w + e) + nw + ne + sw + se) / 12.0f;
  float sub = std::clamp(std::abs(avg - m) / range, 0.0f, 1.0f);
  sub = sub * sub * (3.0f - 2.0f * sub);
  sub = sub * sub * kSubpixel;

  // Horizontal edge (between rows) or vertical, from the second differences across each.
  const float across_rows =
      std::abs(nw + sw - 2.0f * w) + 2.0f * std::abs(n + s - 2.0f * m) + std::abs(ne + se - 2.0f * e);
  const float across_cols =
      std::abs(nw + ne - 2.0f * n) + 2.0f * std::abs(w + e - 2.0f * m) + std::abs(sw + se - 2.0f * s);
  const bool horizontal = across_rows >= across_cols;
  // The neighbour across the edge: the one that differs more.
  const float l1 = horizontal ? n : w, l2 = horizontal ? s : e;
  const bool first = std::abs(l1 - m) >= std::abs(l2 - m);
  const int step = first ? -1 : 1;
  const float side = first ? l1 : l2;
  const float grad = 0.25f * std::max(std::abs(l1 - m), std::abs(l2 - m));
  const float mid = 0.5f * (m + side);
  const int ax = horizontal ? 1 : 0, ay = horizontal ? 0 : 1;        // along the edge
  const int cx = horizontal ? 0 : step, cy = horizontal ? step : 0;  // across it

  // Walk along the edge both ways until the pair of pixels straddling it no
  // longer averages to the edge's middle: the ends of this run of the edge.
  auto pair = [&](int k) {
    const int px = x + k * ax, py = y + k * ay;
    return 0.5f * (l(px, py) + l(px + cx, py + cy)) - mid;
  };
  int d1 = 0, d2 = 0;
  float e1 = 0.0f, e2 = 0.0f;
  bool end1 = false, end2 = false;
  for (int st : kSearch) {
    if (!end1) {
      d1 += st;
      e1 = pair(-d1);
      end1 = std::abs(e1) >= grad;
    }
    if (!end2) {
      d2 += st;
      e2 = pair(d2);
      end2 = std::abs(e2) >= grad;
    }
    if (end1 && end2) break;
  }
  // Distances from the pixel's centre to the ends of the run (half a pixel
  // before the first pixel past it). Near the end where the edge steps
  // toward this pixel's side, the edge covers up to half of the pixel.
  const float dist1 = d1 - 0.5f, dist2 = d2 - 0.5f;
  const float near = std::min(dist1, dist2), span = dist1 + dist2;
  const float e_near = dist1 < dist2 ? e1 : e2;
  const int k_near = dist1 < dist2 ? -d1 : d2;
  // A step of a slanted edge (the edge goes on one row or column over, away
  // from the neighbour across: the pixel there looks like this one), not a
  // corner of a surface (where the edge turns, and a straight edge must stay
  // straight up to it).
  const float beyond = l(x + k_near * ax - cx, y + k_near * ay - cy);
  const bool steps_here = (e_near < 0.0f) != (m - mid < 0.0f) && std::abs(beyond - m) < std::abs(beyond - side);
  float off = steps_here ? 0.5f - near / span : 0.0f;
  off = std::max(off, sub);
  if (off <= 0.0f) return;
  const uint8_t* a = f.at(x, y);
  const uint8_t* b = f.at(x + cx, y + cy);
  for (int c = 0; c < 3; ++c) out[c] = static_cast<uint8_t>(std::lround(a[c] + off * (b[c] - a[c])));
}

// A pixel read as one 32-bit word: where its alpha byte lies in it.
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
constexpr uint32_t kAlpha = 0x000000FFu;
#else
constexpr uint32_t kAlpha = 0xFF000000u;
#endif

void FilterRows(const Frame& f, int y0, int y1) {
  const size_t row = static_cast<size_t>(f.w) * 4;
  std::vector<uint32_t> m(f.w), n(f.w), s(f.w);
  std::vector<uint8_t> on_edge(f.w);
  auto load = [&](std::vector<uint32_t>& v, int y) { std::memcpy(v.data(), f.src + y * f.src_stride, row); };
  for (int y = y0; y < y1; ++y) {
    uint8_t* d = f.dst + y * f.dst_stride;
    load(m, y);
    // The copy, alpha 255 (loops over whole pixels, which the compiler vectorises).
    for (int x = 0; x < f.w; ++x) m[x] |= kAlpha;
    std::memcpy(d, m.data(), row);
    if (y == 0 || y == f.h - 1 || f.w < 3) continue;
    if (!f.ids) {
      for (int x = 1; x < f.w - 1; ++x) FilterPixel(f, x, y, d + 4 * x);
      continue;
    }
    // Only where the surface (the id in alpha) changes.
    load(m, y);
    load(n, y - 1);
    load(s, y + 1);
    for (int x = 1; x < f.w - 1; ++x) {
      const uint32_t a = m[x] & kAlpha;
      on_edge[x] =
          ((n[x] & kAlpha) != a) | ((s[x] & kAlpha) != a) | ((m[x - 1] & kAlpha) != a) | ((m[x + 1] & kAlpha) != a);
    }
    for (int x = 1; x < f.w - 1; ++x)
      if (on_edge[x]) FilterPixel(f, x, y, d + 4 * x);
  }
}

// Runs fn(y0, y1) over [0, h) in `threads` bands of rows, the first on the calling thread.
template <class Fn>
void Bands(int h, int threads, const Fn& fn) {
  threads = std::clamp(threads, 1, std::max(1, h / 16));
  if (threads == 1) {
    fn(0, h);
    return;
  }
  std::vector<std::thread> pool;
  for (int k = 1; k < threads; ++k) pool.emplace_back([&, k] { fn(h * k / threads, h * (k + 1) / threads); });
  fn(0, h / threads);
  for (auto& t : pool) t.join();
}

}  // namespace

void FxaaFilter(const uint8_t* src, std::ptrdiff_t src_stride, uint8_t* dst, std::ptrdiff_t dst_stride, int width,
                int height, int threads, bool alpha_ids) {
  if (width <= 0 || height <= 0) return;
  const Frame f{src, src_stride, dst, dst_stride, width, height, alpha_ids};
  Bands(height, threads, [&](int y0, int y1) { FilterRows(f, y0, y1); });
}

Image Fxaa(const Image& img, int threads, bool alpha_ids) {
  Image out(img.width, img.height);
  const std::ptrdiff_t row = static_cast<std::ptrdiff_t>(img.width) * 4;
  FxaaFilter(img.rgba.data(), row, out.rgba.data(), row, img.width, img.height, threads, alpha_ids);
  return out;
}

Image Downsample(const Image& img, int factor) {
  if (factor <= 0 || img.width % factor || img.height % factor)
    throw std::runtime_error("Downsample: the size must be a multiple of the factor");
  Image out(img.width / factor, img.height / factor);
  const int n = factor * factor;
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x)
      for (int c = 0; c < 4; ++c) {
        int sum = 0;
        for (int j = 0; j < factor; ++j)
          for (int i = 0; i < factor; ++i) sum += img.pixel(x * factor + i, y * factor + j)[c];
        out.pixel(x, y)[c] = static_cast<uint8_t>((sum + n / 2) / n);
      }
  return out;
}

EdgeError EdgeErrorAgainst(const Image& ref, const Image& img, int edge_step) {
  if (ref.width != img.width || ref.height != img.height)
    throw std::runtime_error("EdgeErrorAgainst: the images differ in size");
  EdgeError r;
  double sum_edge = 0.0, sum_all = 0.0;
  for (int y = 0; y < ref.height; ++y)
    for (int x = 0; x < ref.width; ++x) {
      const uint8_t* p = ref.pixel(x, y);
      bool edge = false;
      const int nb[4][2] = {{x - 1, y}, {x + 1, y}, {x, y - 1}, {x, y + 1}};
      for (const auto& q : nb) {
        if (q[0] < 0 || q[1] < 0 || q[0] >= ref.width || q[1] >= ref.height) continue;
        const uint8_t* o = ref.pixel(q[0], q[1]);
        for (int c = 0; c < 3; ++c) edge = edge || std::abs(p[c] - o[c]) > edge_step;
      }
      const uint8_t* v = img.pixel(x, y);
      const double d = (std::abs(p[0] - v[0]) + std::abs(p[1] - v[1]) + std::abs(p[2] - v[2])) / 3.0;
      sum_all += d;
      if (edge) {
        sum_edge += d;
        ++r.edge_pixels;
      }
    }
  const double n = static_cast<double>(ref.width) * ref.height;
  r.mean_abs = r.edge_pixels ? sum_edge / r.edge_pixels : 0.0;
  r.mean_abs_all = n > 0 ? sum_all / n : 0.0;
  r.edge_share = n > 0 ? r.edge_pixels / n : 0.0;
  return r;
}

}  // namespace raven::render
