// Benchmark (not a test): quality and cost of the anti-aliasing modes on
// frames of a real mission. Flies WORLD (default render/bench/mission60.yaml),
// keeps the frame state at a few moments, and renders each with every mode
// at the output size, without the overlay (text is drawn after the filter
// and is the same in every mode). The reference is the same frame rendered
// at 3x the size with 4x multisampling and averaged down (36 samples a
// pixel). Prints, per camera and mode, the mean absolute error [0..255] on
// the reference's edge pixels and on all pixels, and the render cost per
// frame (process CPU time, llvmpipe's threads included, and wall time;
// simulation and encoding excluded). With OUT_DIR, also writes one frame
// per camera and mode, with the overlay, as PNG.
//
//   build/worlds/mission_render/raven_aa_quality [WORLD.yaml] [OUT_DIR] [--size 1280x720]
#include <time.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "render/antialias.h"
#include "engine/cores.h"
#include "render/camera.h"
#include "render/image.h"
#include "render/renderer.h"
#include "worlds/mission_render/mission_renderer.h"
#include "worlds/sim/simulation.h"

using namespace raven;

namespace {

double CpuS() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}
double WallS() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

struct Mode {
  std::string name;
  render::AntiAliasing aa;
};

}  // namespace

int main(int argc, char** argv) {
  std::string world = std::string(RAVEN_SOURCE_ROOT) + "/render/bench/mission60.yaml", out_dir;
  int w = 1280, h = 720;
  std::vector<std::string> pos;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--size" && i + 1 < argc) {
      if (std::sscanf(argv[++i], "%dx%d", &w, &h) != 2) return 2;
    } else {
      pos.push_back(a);
    }
  }
  if (pos.size() > 0) world = pos[0];
  if (pos.size() > 1) out_dir = pos[1];
  constexpr int kFactor = 3, kRepeat = 4;
  const std::vector<double> times = {8.0, 21.0, 34.0, 47.0, 59.0};

  // Fly the mission; keep the frame state at the chosen moments.
  const worlds::WorldSpec spec = worlds::LoadScenario(world);
  worlds::RenderOptions ro;
  ro.width = 64;  // the observer's own frames are not used
  ro.height = 36;
  ro.aa = render::AntiAliasing::kOff;
  worlds::MissionRenderer mr(spec, ro);
  std::vector<render::FrameState> states;
  size_t next = 0;
  worlds::Simulation sim(spec);
  worlds::RunOptions run;
  run.observer = [&](const worlds::Simulation& s) {
    if (mr.observe(s) && next < times.size() && s.time_s() + 1e-9 >= times[next]) {
      states.push_back(mr.frame_state(s));
      ++next;
    }
  };
  sim.run(run);
  const render::Scene& scene = mr.scene();
  std::printf("%s: %zu frames at t =", world.c_str(), states.size());
  for (const auto& f : states) std::printf(" %.2f", f.t_s);
  std::printf(" s, %dx%d, reference %dx%d with 4x MSAA averaged down; load average %s", w, h, kFactor * w, kFactor * h,
              "");
  if (FILE* f = std::fopen("/proc/loadavg", "r")) {
    double l1 = 0, l5 = 0, l15 = 0;
    if (std::fscanf(f, "%lf %lf %lf", &l1, &l5, &l15) == 3) std::printf("%.2f %.2f %.2f", l1, l5, l15);
    std::fclose(f);
  }
  std::printf(", %d cores available\n", engine::CoresAvailable());

  const std::vector<Mode> modes = {{"off", render::AntiAliasing::kOff},
                                   {"fxaa", render::AntiAliasing::kFxaa},
                                   {"msaa4", render::AntiAliasing::kMsaa}};
  for (const std::string cam_name : {"birdseye", "perspective"}) {
    std::vector<render::Image> refs;
    {
      render::RendererOptions o;
      o.width = kFactor * w;
      o.height = kFactor * h;
      o.aa = render::AntiAliasing::kMsaa;
      o.overlay = false;
      render::Renderer r(o);
      for (const auto& f : states) {
        const render::Camera cam = render::CameraByName(scene, f, cam_name, double(w) / h);
        refs.push_back(render::Downsample(r.render(scene, f, cam), kFactor));
      }
    }
    std::printf("\n%-12s %-6s %14s %14s %12s %12s\n", cam_name.c_str(), "mode", "edge MAE", "all MAE", "CPU ms/frame",
                "wall ms/frame");
    for (const Mode& mode : modes) {
      render::RendererOptions o;
      o.width = w;
      o.height = h;
      o.aa = mode.aa;
      o.overlay = false;
      render::Renderer r(o);
      double edge = 0.0, all = 0.0, share = 0.0;
      for (size_t k = 0; k < states.size(); ++k) {
        const render::Camera cam = render::CameraByName(scene, states[k], cam_name, double(w) / h);
        const render::EdgeError e = render::EdgeErrorAgainst(refs[k], r.render(scene, states[k], cam));
        edge += e.mean_abs / states.size();
        all += e.mean_abs_all / states.size();
        share += e.edge_share / states.size();
      }
      const double c0 = CpuS(), w0 = WallS();
      for (int rep = 0; rep < kRepeat; ++rep)
        for (const auto& f : states) r.render(scene, f, render::CameraByName(scene, f, cam_name, double(w) / h));
      const double n = kRepeat * static_cast<double>(states.size());
      std::printf("%-12s %-6s %14.2f %14.3f %12.2f %12.2f   (edge pixels %.1f %%)\n", "", mode.name.c_str(), edge, all,
                  1e3 * (CpuS() - c0) / n, 1e3 * (WallS() - w0) / n, 100.0 * share);
      if (!out_dir.empty() && !states.empty()) {
        std::filesystem::create_directories(out_dir);
        const auto& f0 = states[states.size() / 2];
        render::WritePng(out_dir + "/" + cam_name + "_" + mode.name + "_plain.png",
                         r.render(scene, f0, render::CameraByName(scene, f0, cam_name, double(w) / h)));
        o.overlay = true;
        render::Renderer ro2(o);
        const auto& f = states[states.size() / 2];
        render::WritePng(out_dir + "/" + cam_name + "_" + mode.name + ".png",
                         ro2.render(scene, f, render::CameraByName(scene, f, cam_name, double(w) / h), cam_name));
      }
    }
    if (!out_dir.empty() && !refs.empty())
      render::WritePng(out_dir + "/" + cam_name + "_reference.png", refs[refs.size() / 2]);
  }
  return 0;
}
