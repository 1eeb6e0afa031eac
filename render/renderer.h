// Off-screen OpenGL renderer on OSMesa (no display, no libGL): draws a Scene
// at a FrameState from a Camera into an Image, lit and multisampled, with a
// text overlay. Reads plain data only; it has no access to any simulation.
#pragma once

#include <memory>
#include <string>

#include "render/antialias.h"
#include "render/camera.h"
#include "render/image.h"
#include "render/scene.h"

namespace raven::render {

struct RendererOptions {
  int width = 1280, height = 720;         // [px]
  AntiAliasing aa = AntiAliasing::kFxaa;  // render/antialias.h
  int samples = 4;                        // multisamples with AntiAliasing::kMsaa (llvmpipe gives 4)
  bool overlay = true;                    // title, time, legend, FrameState::overlay lines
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

// Tiles equally sized images into a grid, `cols` per row, row-major. With
// `border` > 0, a line that many pixels wide (over the tiles' edges, so the
// size stays cols x rows tiles) separates neighbouring tiles.
Image ComposeGrid(const std::vector<const Image*>& tiles, int cols, int border = 0);

// Marks a tile whose run has ended and which now holds its last frame:
// dimmed, with `text` (e.g. "ended at 29.40 s") in a box across its middle.
void MarkHeld(Image& tile, const std::string& text);

// The radius of the ring that marks a collision or crash [m]: larger than a
// quadrotor, so the ring shows around a vehicle that crashed where it stands.
constexpr double kContactRingM = 0.5;

// The overlay's font size [px] on a frame `height` pixels high.
int OverlayFontPx(int height);

// Where the drop shadow of the point p_W falls on the floor: along the key
// light, so it lies further from the vehicle the higher the vehicle flies
// (the altitude cue of the top-down view).
Eigen::Vector3d ShadowOnFloor(const Eigen::Vector3d& p_W);

// A vehicle's height above the floor: the bottom of its body [m], >= 0.
double AltitudeM(const VehicleGeom& g, const VehicleFrame& v);
// The label drawn beside a vehicle: "q2 1.0 m", or "q2 0.0 m down".
std::string AltitudeLabel(const VehicleGeom& g, const VehicleFrame& v);

// The scale bar of orthographic (top-down) views: its length [m] for a view
// showing `px_per_m` pixels per metre (1 m unless that is too short or too long).
double ScaleBarM(double px_per_m, int width);

}  // namespace raven::render
