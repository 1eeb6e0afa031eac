// Off-screen OpenGL renderer on OSMesa (no display, no libGL): draws a Scene
// at a FrameState from a Camera into an Image, lit and multisampled, with a
// text overlay. Reads plain data only; it has no access to any simulation.
#pragma once

#include <memory>
#include <string>

#include "render/camera.h"
#include "render/image.h"
#include "render/scene.h"

namespace raven::render {

struct RendererOptions {
  int width = 1280, height = 720;  // [px]
  int samples = 4;                 // multisample anti-aliasing; 0 = off
  bool overlay = true;             // title, time, legend, FrameState::overlay lines
  Palette palette;
};

class Renderer {
 public:
  // Creates the OSMesa context; throws std::runtime_error if it cannot.
  explicit Renderer(const RendererOptions& opts);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Draws one frame. `camera_label` is shown in the overlay.
  const Image& render(const Scene& scene, const FrameState& state, const Camera& camera,
                      const std::string& camera_label = "");
  const RendererOptions& options() const { return opts_; }
  // Samples actually in use (the driver may give fewer than asked).
  int samples() const;
  // GL_RENDERER string, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)".
  std::string gl_renderer() const;

 private:
  struct Impl;
  RendererOptions opts_;
  std::unique_ptr<Impl> impl_;
};

// Tiles equally sized images into a grid, `cols` per row, row-major.
Image ComposeGrid(const std::vector<const Image*>& tiles, int cols);

// The overlay's font size [px] on a frame `height` pixels high.
int OverlayFontPx(int height);

}  // namespace raven::render
