// MissionRenderer: the observer that renders a mission while it flies, for
// `raven render`, `raven run --render`, `raven compare --render` and
// `raven bench`; the static scene of a scenario; and the check of render
// options before any simulation time is spent.
#pragma once

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "render/renderer.h"
#include "render/scene.h"
#include "worlds/scenario/scenario.h"

namespace raven::worlds {

class Simulation;

struct RenderOptions {
  std::string video_path;                                 // .mp4 to write; "" = no video
  std::string frames_dir;                                 // PNG per frame (frame_000000.png ...); "" = none
  int width = 1280, height = 720;                         // [px], even
  double fps = 30.0;                                      // frames per second of simulated time
  std::string camera = "birdseye";                        // birdseye, perspective, follow:NAME
  double trail_s = 10.0;                                  // trail length [s of simulated time]
  render::AntiAliasing aa = render::AntiAliasing::kFxaa;  // off, fxaa (edge filter), msaa
  int samples = 4;                                        // multisamples with AntiAliasing::kMsaa
  double from_s = 0.0;                                    // first frame at or after this simulated time [s]; the run is
                                                          // still simulated from 0, only the earlier frames are skipped
  std::vector<std::string> overlay;                       // extra overlay lines (e.g. combination, theta_fail)
};

// How long a collision or crash stays marked in the scene: fully for
// kContactHoldS, then fading out over kContactFadeS [s of simulated time].
constexpr double kContactHoldS = 3.0, kContactFadeS = 2.0;

// The static scene of a scenario: room, walls, obstacles, vehicle geometry and colours.
render::Scene SceneFromSpec(const WorldSpec& spec);

// One line naming the first problem (ffmpeg missing, odd frame size, output
// not writable, unknown camera), or "" if the options are usable. Creates
// missing output folders. Meant to run before any simulation time is spent.
std::string ValidateRenderOptions(const WorldSpec& spec, const RenderOptions& opts);
// Why `from_s` is not a usable start of the recording (negative, not below
// the duration, or after the last frame at `fps`), or "". Without the
// option's name, which the caller puts in front.
std::string ValidateRenderFrom(const WorldSpec& spec, double from_s, double fps);

// Observer that renders a frame every 1/fps of simulated time and sends it
// to ffmpeg and/or PNG files (neither, if both paths are empty: then use the
// Image that observe() returns, e.g. as one tile of render::ComposeGrid for
// a 2x2 comparison stepped in lockstep). It only reads the simulation.
//
//   MissionRenderer mr(spec, ropts);            // throws std::runtime_error
//   RunOptions run; run.observer = [&](const Simulation& s) { mr.observe(s); };
//   sim.run(run);
//   mr.finish();                                // closes and renames the video
class MissionRenderer {
 public:
  MissionRenderer(const WorldSpec& spec, const RenderOptions& opts);
  ~MissionRenderer();
  // Renders if a frame is due at sim.time_s() (and it is not before
  // from_s); returns that frame, else nullptr. Call it after every step: it
  // also notes where collisions and crashes happen.
  const render::Image* observe(const Simulation& sim);
  // Flushes and closes the video (the file appears under its final name).
  void finish();

  long long frames() const { return frames_; }
  // Simulated time of the first and the last frame rendered [s] (NaN before any).
  double first_frame_s() const { return first_frame_s_; }
  double last_frame_s() const { return last_frame_s_; }
  double render_wall_s() const { return render_s_; }  // drawing and reading back [s]
  double output_wall_s() const { return output_s_; }  // piping to ffmpeg and writing PNGs [s]
  // The state that a frame at this moment shows (for tests and composites).
  render::FrameState frame_state(const Simulation& sim);
  const render::Scene& scene() const { return scene_; }

 private:
  struct Impl;
  // The trails' sample at this moment (at every frame time, rendered or not).
  void sample_trails(const Simulation& sim);
  // New collisions and crashes since the last call, marked where they happened.
  void note_contacts(const Simulation& sim);

  std::unique_ptr<Impl> impl_;
  render::Scene scene_;
  RenderOptions opts_;
  long long frames_ = 0;
  double first_frame_s_ = NAN, last_frame_s_ = NAN;
  double render_s_ = 0.0, output_s_ = 0.0;
};

}  // namespace raven::worlds
