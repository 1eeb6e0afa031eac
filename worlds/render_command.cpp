#include "worlds/render_command.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <regex>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "render/camera.h"
#include "render/plot_f16.h"
#include "render/image.h"
#include "render/plot.h"
#include "render/video.h"
#include "vehicles/rotor.h"
#include "worlds/simulation.h"

namespace raven::worlds {

namespace fs = std::filesystem;

render::Scene SceneFromSpec(const WorldSpec& spec) {
  render::Scene s;
  s.title = spec.name;
  s.room_m = spec.room.size_m;
  s.walls = spec.room.walls;
  for (const ObstacleSpec& o : spec.obstacles) {
    render::ObstacleGeom g;
    g.type = o.type == "box" ? render::ObstacleGeom::Type::kBox : render::ObstacleGeom::Type::kPillar;
    g.position_m = o.position_m;
    g.radius_m = o.radius_m;
    g.height_m = o.height_m;
    g.size_m = o.size_m;
    s.obstacles.push_back(g);
  }
  for (size_t i = 0; i < spec.vehicles.size(); ++i) {
    const VehicleSpec& v = spec.vehicles[i];
    render::VehicleGeom g;
    g.name = v.name;
    g.arm_m = v.params.arm_m;
    g.rotor_radius_m = v.params.rotor_radius_m;
    g.body_height_m = v.params.body_height_m;
    g.colour = render::VehiclePalette(static_cast<int>(i));
    const auto m = vehicles::RotorSetModel::FromParams(v.params, spec.gravity_mps2);
    for (int k = 0; k < 4; ++k) g.hubs_B[k] = m.p_B[k];
    s.vehicles.push_back(g);
  }
  return s;
}

namespace {

// Checks that a file can be created at `path` (creating its folder).
std::string CheckWritableFile(const std::string& path, const std::string& what) {
  const fs::path p(path);
  if (p.filename().empty()) return what + " '" + path + "' names a folder, not a file";
  std::error_code ec;
  if (fs::is_directory(p, ec)) return what + " '" + path + "' is a folder";
  const fs::path dir = p.parent_path().empty() ? fs::path(".") : p.parent_path();
  fs::create_directories(dir, ec);
  if (ec) return what + " '" + path + "': cannot create folder " + dir.string() + ": " + ec.message();
  const std::string probe = path + ".partial";
  {
    std::ofstream f(probe, std::ios::binary);
    if (!f) return what + " '" + path + "' cannot be written";
  }
  fs::remove(probe, ec);
  return "";
}

std::string CheckWritableDir(const std::string& dir, const std::string& what) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) return what + " '" + dir + "': cannot create folder" + (ec ? ": " + ec.message() : "");
  return CheckWritableFile((fs::path(dir) / ".raven_write_test").string(), what);
}

std::string Fixed(double v, int d) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", d, v);
  return b;
}

}  // namespace

std::string ValidateRenderOptions(const WorldSpec& spec, const RenderOptions& o) {
  std::string bad = render::ValidateVideoSize(o.width, o.height);
  if (!bad.empty()) return "--size: " + bad;
  if (!(o.fps > 0.0) || o.fps > 240.0) return "--fps: must be in (0, 240], got " + Fixed(o.fps, 3);
  bad = render::ValidateCameraName(SceneFromSpec(spec), o.camera);
  if (!bad.empty()) return "--camera: " + bad;
  if (!o.video_path.empty()) {
    if (render::FindExecutable("ffmpeg").empty())
      return "ffmpeg not found on PATH; it is needed for " + o.video_path + " (apt-get install ffmpeg)";
    bad = CheckWritableFile(o.video_path, "--out");
    if (!bad.empty()) return bad;
  }
  if (!o.frames_dir.empty()) {
    bad = CheckWritableDir(o.frames_dir, "--frames-dir");
    if (!bad.empty()) return bad;
  }
  return "";
}

struct MissionRenderer::Impl {
  std::unique_ptr<render::Renderer> renderer;
  std::unique_ptr<render::VideoEncoder> video;
  std::vector<std::deque<std::pair<double, Eigen::Vector3d>>> trails;
  long long next_frame = 0;  // index of the next frame due
};

MissionRenderer::MissionRenderer(const WorldSpec& spec, const RenderOptions& opts)
    : impl_(std::make_unique<Impl>()), scene_(SceneFromSpec(spec)), opts_(opts) {
  const std::string bad = ValidateRenderOptions(spec, opts);
  if (!bad.empty()) throw std::runtime_error(bad);
  render::RendererOptions ro;
  ro.width = opts.width;
  ro.height = opts.height;
  ro.samples = opts.samples;
  impl_->renderer = std::make_unique<render::Renderer>(ro);
  impl_->trails.resize(scene_.vehicles.size());
  if (!opts.video_path.empty()) {
    render::VideoOptions vo;
    vo.width = opts.width;
    vo.height = opts.height;
    vo.fps = opts.fps;
    impl_->video = std::make_unique<render::VideoEncoder>(opts.video_path, vo);
  }
}

MissionRenderer::~MissionRenderer() = default;

render::FrameState MissionRenderer::frame_state(const Simulation& sim) {
  render::FrameState f;
  const double t = sim.time_s();
  f.t_s = t;
  const int n = std::min<int>(sim.num_vehicles(), static_cast<int>(scene_.vehicles.size()));
  for (int i = 0; i < n; ++i) {
    render::VehicleFrame v;
    const engine::BodyState b = sim.vehicle_state(i);
    v.p_W = b.p_WB;
    v.q_WB = b.q_WB;
    v.lambda = sim.rotor_state(i).lambda;
    v.command_W = sim.command(i);
    v.crashed = sim.crashed(i);
    auto& trail = impl_->trails[i];
    if (trail.empty() || trail.back().first < t) trail.emplace_back(t, v.p_W);
    while (!trail.empty() && trail.front().first < t - opts_.trail_s) trail.pop_front();
    for (const auto& [ts, p] : trail) v.trail_W.push_back(p);
    f.vehicles.push_back(std::move(v));
  }
  for (const auto& l : opts_.overlay) f.overlay.push_back(l);
  // The latest events, newest last.
  const auto& ev = sim.events();
  const size_t first = ev.size() > 4 ? ev.size() - 4 : 0;
  for (size_t k = first; k < ev.size(); ++k)
    f.overlay.push_back(Fixed(ev[k].t_s, 2) + " s  " + ev[k].vehicle + "  " + ev[k].kind + ": " + ev[k].detail);
  return f;
}

const render::Image* MissionRenderer::observe(const Simulation& sim) {
  const double t = sim.time_s();
  // Frame k is due at k / fps of simulated time, whatever the physics rate.
  const double due = impl_->next_frame / opts_.fps;
  if (t + 1e-9 < due) return nullptr;
  impl_->next_frame = static_cast<long long>(std::floor(t * opts_.fps + 1e-6)) + 1;
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  const render::FrameState f = frame_state(sim);
  const render::Camera cam =
      render::CameraByName(scene_, f, opts_.camera, static_cast<double>(opts_.width) / opts_.height);
  const render::Image& img = impl_->renderer->render(scene_, f, cam, opts_.camera);
  const auto t1 = Clock::now();
  if (impl_->video) impl_->video->write(img);
  if (!opts_.frames_dir.empty()) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06lld.png", frames_);
    render::WritePng((fs::path(opts_.frames_dir) / name).string(), img, 1);
  }
  const auto t2 = Clock::now();
  render_s_ += std::chrono::duration<double>(t1 - t0).count();
  output_s_ += std::chrono::duration<double>(t2 - t1).count();
  ++frames_;
  return &img;
}

void MissionRenderer::finish() {
  if (!impl_->video) return;
  const auto t0 = std::chrono::steady_clock::now();
  impl_->video->finish();
  output_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  impl_->video.reset();
}

namespace {

// Loads the scenario or prints its one-line error and fails with exit code 2.
WorldSpec LoadOrFail(const std::string& path, const std::vector<std::string>& sets) {
  try {
    return LoadScenario(path, sets);
  } catch (const ScenarioError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    throw CLI::RuntimeError(2);
  }
}

[[noreturn]] void Fail(const std::string& msg, int code) {
  std::fprintf(stderr, "raven: error: %s\n", msg.c_str());
  throw CLI::RuntimeError(code);
}

struct RenderArgs {
  std::string world, out, size = "1280x720", camera, frames_dir;
  double fps = 30.0, trail_s = 10.0;
  int samples = 4;
  std::vector<std::string> sets;
  long long seed = -1;
  bool quiet = false;
};

struct PlotArgs {
  std::string run_dir, out, world;
  std::vector<std::string> sets;
  bool no_svg = false;
};

void RunRender(const RenderArgs& a, const CLI::Option* seed_opt) {
  WorldSpec spec = LoadOrFail(a.world, a.sets);
  if (seed_opt->count() > 0) {
    if (a.seed < 0) Fail("--seed: must be a whole number >= 0, got " + std::to_string(a.seed), 2);
    spec.seed = static_cast<uint64_t>(a.seed);
  }
  RenderOptions ro;
  std::smatch m;
  static const std::regex kSize("^([0-9]{1,5})x([0-9]{1,5})$");
  if (!std::regex_match(a.size, m, kSize)) Fail("--size: expected WIDTHxHEIGHT such as 1280x720, got '" + a.size + "'", 2);
  ro.width = std::stoi(m[1]);
  ro.height = std::stoi(m[2]);
  ro.fps = a.fps;
  ro.camera = !a.camera.empty() ? a.camera : (!spec.camera.empty() ? spec.camera : "birdseye");
  ro.frames_dir = a.frames_dir;
  ro.trail_s = a.trail_s;
  ro.samples = a.samples;
  ro.video_path = a.out.empty() && a.frames_dir.empty()
                      ? "out/" + (fs::path(a.world).stem().empty() ? std::string("run") : fs::path(a.world).stem().string()) +
                            "/mission.mp4"
                      : a.out;
  // Everything that can be checked is checked before any simulation time is spent.
  const std::string bad = ValidateRenderOptions(spec, ro);
  if (!bad.empty()) Fail(bad, 2);

  const auto t0 = std::chrono::steady_clock::now();
  std::unique_ptr<MissionRenderer> mr;
  try {
    mr = std::make_unique<MissionRenderer>(spec, ro);
  } catch (const std::exception& e) {
    Fail(e.what(), 1);
  }
  Simulation sim(spec);
  RunOptions run;
  run.progress = !a.quiet;
  run.scenario_path = a.world;
  run.observer = [&](const Simulation& s) { mr->observe(s); };
  try {
    sim.run(run);
    mr->finish();
  } catch (const std::exception& e) {
    Fail(e.what(), 1);
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("rendered %lld frames %dx%d (%s, %.4g fps of simulated time, %.1f s simulated)\n", mr->frames(), ro.width,
              ro.height, ro.camera.c_str(), ro.fps, sim.time_s());
  std::printf("wall %.2f s: simulate %.2f s, render %.2f s, encode/write %.2f s; %.1f frames/s\n", wall,
              wall - mr->render_wall_s() - mr->output_wall_s(), mr->render_wall_s(), mr->output_wall_s(),
              wall > 0 ? mr->frames() / wall : 0.0);
  if (!ro.video_path.empty()) std::printf("wrote %s\n", ro.video_path.c_str());
  if (!ro.frames_dir.empty()) std::printf("wrote %lld PNG frames to %s\n", mr->frames(), ro.frames_dir.c_str());
}

void RunPlot(const PlotArgs& a) {
  render::PlotOptions po;
  po.run_dir = a.run_dir;
  po.out_dir = a.out;
  po.svg = !a.no_svg;
  if (!a.out.empty()) {  // an unwritable --out is a usage error, found before any plotting
    const std::string bad = CheckWritableDir(a.out, "--out");
    if (!bad.empty()) Fail(bad, 2);
  }
  if (render::FindExecutable("gnuplot").empty()) Fail("gnuplot not found on PATH (apt-get install gnuplot-nox)", 2);
  // An F-16 benchmark folder (raven f16 --series --out DIR): figs. 4-6 to 4-10.
  bool f16 = false;
  if (fs::is_directory(a.run_dir))
    for (const auto& e : fs::directory_iterator(a.run_dir))
      f16 = f16 || e.path().filename().string().rfind("table_tau", 0) == 0;
  if (f16 && !fs::exists(fs::path(a.run_dir) / "timeseries.csv")) {
    try {
      for (const auto& f : render::PlotF16(a.run_dir, a.out, !a.no_svg)) std::printf("wrote %s\n", f.c_str());
    } catch (const std::exception& e) {
      Fail(e.what(), 1);
    }
    return;
  }
  if (!fs::exists(fs::path(a.run_dir) / "timeseries.csv"))
    Fail(a.run_dir + ": no timeseries.csv here (give the folder a `raven run` or `raven f16` wrote)", 2);
  // The scenario (given, or recorded in summary.json) supplies the room and obstacles.
  std::string world = a.world;
  if (world.empty()) {
    std::ifstream in(fs::path(a.run_dir) / "summary.json");
    if (in) {
      try {
        const nlohmann::json j = nlohmann::json::parse(in);
        if (j.contains("source") && j["source"].is_string() && fs::exists(j["source"].get<std::string>()))
          world = j["source"].get<std::string>();
      } catch (const std::exception&) {
      }
    }
  }
  if (!world.empty()) {
    const WorldSpec spec = LoadOrFail(world, a.sets);
    po.room_m = spec.room.size_m.head<2>();
    for (const ObstacleSpec& o : spec.obstacles) {
      render::PlotCircle c;
      c.centre_m = o.position_m.head<2>();
      c.radius_m = o.type == "box" ? 0.5 * o.size_m.head<2>().norm() : o.radius_m;
      c.label = o.name;
      po.obstacles.push_back(c);
    }
  }
  try {
    const render::PlotResult r = render::PlotRun(po);
    for (const auto& f : r.files) std::printf("wrote %s\n", f.c_str());
    for (const auto& s : r.skipped) std::printf("skipped %s\n", s.c_str());
  } catch (const std::exception& e) {
    Fail(e.what(), 1);
  }
}

}  // namespace

void AddRenderCommand(CLI::App& app) {
  auto ra = std::make_shared<RenderArgs>();
  CLI::App* r = app.add_subcommand("render", "Simulate a scenario and render it to an MP4 video (and/or PNG frames).");
  r->add_option("world", ra->world, "Scenario file (YAML)")->required();
  r->add_option("--out", ra->out, "Video file (.mp4); default out/<scenario>/mission.mp4");
  r->add_option("--size", ra->size, "Frame size WIDTHxHEIGHT, both even (default 1280x720)");
  r->add_option("--fps", ra->fps, "Frames per second of simulated time (default 30)");
  r->add_option("--camera", ra->camera, "birdseye, perspective or follow:NAME (default: the scenario's camera, else birdseye)");
  r->add_option("--frames-dir", ra->frames_dir, "Also write every frame as PNG into this folder");
  r->add_option("--trail", ra->trail_s, "Trail length [s] (default 10)");
  r->add_option("--msaa", ra->samples, "Multisample anti-aliasing samples, 0 = off (default 4)");
  CLI::Option* seed_opt = r->add_option("--seed", ra->seed, "Run seed, a whole number >= 0");
  r->add_option("--set", ra->sets, "Override a scenario key by dotted path (repeatable)");
  r->add_flag("--quiet,-q", ra->quiet, "No progress line");
  r->callback([ra, seed_opt]() { RunRender(*ra, seed_opt); });

  auto pa = std::make_shared<PlotArgs>();
  CLI::App* p = app.add_subcommand("plot", "Draw a run's figures (PNG and SVG) from its timeseries.csv with gnuplot.");
  p->add_option("run_dir", pa->run_dir, "Folder written by raven run (holds timeseries.csv)")->required();
  p->add_option("--out", pa->out, "Folder for the figures (default RUN_DIR/plots)");
  p->add_option("--world", pa->world, "Scenario for room and obstacles (default: the one in summary.json)");
  p->add_option("--set", pa->sets, "Scenario overrides, as for the run (repeatable)");
  p->add_flag("--no-svg", pa->no_svg, "PNG only");
  p->callback([pa]() { RunPlot(*pa); });
}

}  // namespace raven::worlds
