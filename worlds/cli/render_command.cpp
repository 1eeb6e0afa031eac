#include "worlds/cli/commands.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "render/camera.h"
#include "render/plot_f16.h"
#include "render/image.h"
#include "render/plot.h"
#include "render/video.h"
#include "engine/format.h"
#include "engine/log.h"
#include "worlds/cli/internal/common.h"
#include "worlds/experiments/plot_folders.h"
#include "worlds/mission_render/mission_renderer.h"
#include "vehicles/rotor.h"
#include "worlds/sim/simulation.h"

namespace raven::worlds {

namespace fs = std::filesystem;

namespace {

using cli::Fail;

// Loads the scenario or prints its one-line error and fails with exit code 2.
WorldSpec LoadOrFail(const std::string& path, const std::vector<std::string>& sets) {
  try {
    return LoadScenario(path, sets);
  } catch (const ScenarioError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    throw CLI::RuntimeError(2);
  }
}

struct RenderArgs {
  std::string world, out, size = "1280x720", camera, frames_dir;
  double fps = 30.0, trail_s = 10.0, from_s = 0.0;
  std::string aa;  // --aa: off, fxaa, msaa4 ...; "" = the default (fxaa)
  int msaa = 4;    // --msaa N (kept): N > 0 is --aa msaaN, 0 is --aa off
  bool msaa_given = false;
  std::vector<std::string> sets;
  std::string seed;  // --seed, parsed by cli::ParseSeed
  bool quiet = false;
};

struct PlotArgs {
  std::string run_dir, out, world;
  std::vector<std::string> sets;
  bool no_svg = false;
};

// The video's options from the command line; a bad one fails with exit 2
// before any simulation time is spent.
RenderOptions RenderOptionsFor(const RenderArgs& a, const WorldSpec& spec) {
  RenderOptions ro;
  if (!a.out.empty()) cli::CheckVideoName(a.out, "--out");
  cli::ParseSize(a.size, "--size", &ro.width, &ro.height);
  ro.fps = a.fps;
  ro.camera = !a.camera.empty() ? a.camera : (!spec.camera.empty() ? spec.camera : "birdseye");
  ro.frames_dir = a.frames_dir;
  if (!(a.trail_s >= 0.0) || !(a.trail_s <= 3600.0))
    Fail("--trail: must be from 0 to 3600 s (the longest mission), got " + engine::Significant(a.trail_s, 6), 2);
  ro.trail_s = a.trail_s;
  if (!a.aa.empty() && a.msaa_given)
    Fail("--aa and --msaa: give one of them (--msaa N is --aa msaaN, --msaa 0 is --aa off)", 2);
  if (!a.aa.empty()) {
    const std::string bad = render::ParseAntiAliasing(a.aa, &ro.aa, &ro.samples);
    if (!bad.empty()) Fail("--aa: " + bad, 2);
  } else if (a.msaa_given) {
    if (a.msaa < 0 || a.msaa > 64)
      Fail("--msaa: must be 0 (off) or a number of samples up to 64, got " + std::to_string(a.msaa), 2);
    ro.aa = a.msaa == 0 ? render::AntiAliasing::kOff : render::AntiAliasing::kMsaa;
    ro.samples = a.msaa;
  }
  ro.from_s = a.from_s;
  ro.video_path = a.out.empty() && a.frames_dir.empty() ? cli::DefaultOutDir(a.world) + "/mission.mp4" : a.out;
  const std::string bad = ValidateRenderOptions(spec, ro);
  if (!bad.empty()) Fail(bad, 2);
  // One writer per video: a second render into it is refused before it flies.
  if (!ro.video_path.empty())
    if (const std::string busy = engine::LockOutputFile(ro.video_path); !busy.empty()) Fail("--out: " + busy, 2);
  return ro;
}

// Frames, time split between simulating, rendering and writing, and the files written.
void PrintRenderReport(const RenderOptions& ro, const MissionRenderer& mr, const Simulation& sim, double wall) {
  std::printf("rendered %lld frames %dx%d (%s, %.4g fps of simulated time, %.1f s simulated)\n", mr.frames(), ro.width,
              ro.height, ro.camera.c_str(), ro.fps, sim.time_s());
  if (mr.frames() > 0) std::printf("frames from t = %.3f s to t = %.3f s\n", mr.first_frame_s(), mr.last_frame_s());
  std::printf("wall %.2f s: simulate %.2f s, render %.2f s, encode/write %.2f s; %.1f frames/s\n", wall,
              wall - mr.render_wall_s() - mr.output_wall_s(), mr.render_wall_s(), mr.output_wall_s(),
              wall > 0 ? mr.frames() / wall : 0.0);
  if (!ro.video_path.empty()) std::printf("wrote %s\n", ro.video_path.c_str());
  if (!ro.frames_dir.empty()) std::printf("wrote %lld PNG frames to %s\n", mr.frames(), ro.frames_dir.c_str());
}

void RunRender(const RenderArgs& a, const CLI::Option* seed_opt) {
  WorldSpec spec = LoadOrFail(a.world, a.sets);
  if (const std::optional<uint64_t> seed = cli::GivenSeed(*seed_opt, a.seed)) spec.seed = *seed;
  const RenderOptions ro = RenderOptionsFor(a, spec);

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
  PrintRenderReport(ro, *mr, sim, wall);
}

// An F-16 benchmark folder (raven f16 --series --out DIR) has table_tau* files.
bool IsF16Folder(const std::string& dir) {
  bool f16 = false;
  if (fs::is_directory(dir))
    for (const auto& e : fs::directory_iterator(dir))
      f16 = f16 || e.path().filename().string().rfind("table_tau", 0) == 0;
  return f16;
}

// What summary.json in `run_dir` says of the run, for the figures: which run
// it is (scenario, loops, seed) and its events. Nothing when it is absent or
// unreadable (the time series alone still plots).
void AddRunInfo(const std::string& run_dir, render::PlotOptions* po) {
  const std::optional<nlohmann::json> read =
      engine::ReadJsonObject((fs::path(run_dir) / "summary.json").string(), nullptr);
  if (!read) return;
  try {
    const nlohmann::json& j = *read;
    std::string label = j.value("scenario", std::string());
    std::string loops;
    if (j.contains("inner_loop") && j["inner_loop"].is_string()) loops = "inner " + j["inner_loop"].get<std::string>();
    if (j.contains("outer_loop") && j["outer_loop"].is_string())
      loops += (loops.empty() ? "" : ", ") + std::string("outer ") + j["outer_loop"].get<std::string>();
    if (!loops.empty()) label += (label.empty() ? "" : ": ") + loops;
    if (j.contains("seed") && j["seed"].is_number_unsigned())
      label += (label.empty() ? "" : ", ") + std::string("seed ") + std::to_string(j["seed"].get<unsigned long long>());
    if (j.value("status", std::string("ok")) != "ok") label += " (" + j["status"].get<std::string>() + ")";
    po->run_label = label;
    if (j.contains("events") && j["events"].is_array())
      for (const auto& e : j["events"]) {
        if (!e.is_object() || !e.contains("t_s") || !e["t_s"].is_number()) continue;
        po->events.push_back({e["t_s"].get<double>(), e.value("vehicle", std::string()), e.value("kind", std::string()),
                              e.value("detail", std::string())});
      }
    if (j.contains("health") && j["health"].is_object() && j["health"].contains("monitor")) {
      const nlohmann::json& m = j["health"]["monitor"];
      if (m.value("degraded_below", nlohmann::json()).is_number())
        po->health_degraded_below = m["degraded_below"].get<double>();
      if (m.value("healthy_above", nlohmann::json()).is_number())
        po->health_healthy_above = m["healthy_above"].get<double>();
    }
  } catch (const std::exception&) {
    po->run_label.clear();
    po->events.clear();
    po->health_degraded_below = po->health_healthy_above = NAN;
  }
}

// The room and the obstacles (as circles seen from above) of the scenario.
void AddScenarioShapes(const WorldSpec& spec, render::PlotOptions* po) {
  po->room_m = spec.room.size_m.head<2>();
  for (const ObstacleSpec& o : spec.obstacles) {
    render::PlotCircle c;
    c.centre_m = o.position_m.head<2>();
    c.radius_m = o.type == "box" ? 0.5 * o.size_m.head<2>().norm() : o.radius_m;
    c.label = o.name;
    po->obstacles.push_back(c);
  }
}

// What RunPlot does once the input is known to be a folder it can plot.
void PlotInto(const PlotArgs& a) {
  render::PlotOptions po;
  po.run_dir = a.run_dir;
  po.out_dir = a.out;
  po.svg = !a.no_svg;
  // An F-16 benchmark folder: figs. 4-6 to 4-10.
  if (IsF16Folder(a.run_dir) && !fs::exists(fs::path(a.run_dir) / "timeseries.csv")) {
    for (const auto& f : render::PlotF16(a.run_dir, a.out, !a.no_svg)) std::printf("wrote %s\n", f.c_str());
    return;
  }
  // A compare folder: the runs side by side; a sweep folder: its missions against theta_fail.
  if (IsCompareFolder(a.run_dir) || IsSweepFolder(a.run_dir)) {
    std::optional<WorldSpec> shapes;
    if (!a.world.empty()) shapes = LoadOrFail(a.world, a.sets);
    const std::vector<std::string> files = IsCompareFolder(a.run_dir)
                                               ? PlotCompareFolder(a.run_dir, a.out, shapes ? &*shapes : nullptr)
                                               : PlotSweepFolder(a.run_dir, a.out);
    for (const auto& f : files)
      if (fs::path(f).extension() == ".png") std::printf("wrote %s\n", f.c_str());
    return;
  }
  // The scenario (given, or recorded in summary.json: its file, else its
  // text) supplies the room and obstacles.
  if (!a.world.empty()) {
    AddScenarioShapes(LoadOrFail(a.world, a.sets), &po);
  } else {
    std::string why;
    if (const std::optional<WorldSpec> spec = RecordedScenario(a.run_dir, &why))
      AddScenarioShapes(*spec, &po);
    else
      std::fprintf(stderr,
                   "raven: warning: %s; the trajectory is drawn without the room and obstacles (give --world)\n",
                   why.c_str());
  }
  AddRunInfo(a.run_dir, &po);
  const render::PlotResult r = render::PlotRun(po);
  for (const auto& f : r.files) std::printf("wrote %s\n", f.c_str());
  for (const auto& s : r.skipped) std::printf("skipped %s\n", s.c_str());
}

// Exit 2 for input that is not what raven wrote (a folder of another kind,
// a time series cut short or edited), 1 for a failure to plot or write;
// either way an --out folder this command created is removed again, so a
// failed plot leaves nothing behind.
void RunPlot(const PlotArgs& a) {
  const bool plottable = (IsF16Folder(a.run_dir) && !fs::exists(fs::path(a.run_dir) / "timeseries.csv")) ||
                         IsCompareFolder(a.run_dir) || IsSweepFolder(a.run_dir) ||
                         fs::exists(fs::path(a.run_dir) / "timeseries.csv");
  if (!plottable)
    Fail(a.run_dir +
             ": no timeseries.csv, compare.csv or sweep.json here (give a folder that `raven run`, "
             "`raven compare`, `raven sweep` or `raven f16` wrote)",
         2);
  bool created = false;
  if (!a.out.empty()) {  // an unwritable --out is a usage error, found before any plotting
    std::error_code ec;
    created = !fs::exists(fs::symlink_status(a.out, ec));
    const std::string bad = cli::CheckOutDir(a.out);
    if (!bad.empty()) Fail(bad, 2);
  } else if (fs::is_directory(a.run_dir)) {  // the figures go into the run's folder: one writer there too
    if (const std::string bad = engine::RefuseLinkedFolder((fs::path(a.run_dir) / "plots").string()); !bad.empty())
      Fail(bad, 2);
    if (const std::string busy = engine::LockOutputDir(a.run_dir); !busy.empty()) Fail(busy, 2);
  }
  auto undo = [&]() {
    if (!created) return;
    std::error_code ec;
    fs::remove(fs::path(a.out) / ".raven.lock", ec);
    fs::remove(fs::path(a.out) / ".raven-kind", ec);
    fs::remove(a.out, ec);  // only if nothing else is in it
  };
  try {
    if (render::FindExecutable("gnuplot").empty()) Fail("gnuplot not found on PATH (apt-get install gnuplot-nox)", 2);
    PlotInto(a);
  } catch (const CLI::RuntimeError&) {
    undo();
    throw;
  } catch (const render::BadInput& e) {
    undo();
    Fail(e.what(), 2);
  } catch (const std::exception& e) {
    undo();
    Fail(e.what(), 1);
  }
}

}  // namespace

void AddRenderCommand(CLI::App& app) {
  auto ra = std::make_shared<RenderArgs>();
  CLI::App* r = app.add_subcommand("render", "Simulate a scenario and render it to an MP4 video (and/or PNG frames).");
  r->add_option("world", ra->world, "Scenario file (YAML), or a built-in world's name")
      ->required()
      ->transform([](std::string w) { return cli::ResolveWorld(w); }, "", "");
  r->add_option("--out", ra->out,
                "Video file, MP4 (H.264): a name ending in .mp4 (another extension is refused); "
                "default out/<scenario>/mission.mp4");
  r->add_option("--size", ra->size, "Frame size WIDTHxHEIGHT, both even (default 1280x720)");
  r->add_option("--fps", ra->fps, "Frames per second of simulated time, 1 to 240 (default 30)");
  r->add_option("--camera", ra->camera,
                "birdseye, perspective or follow:NAME (default: the scenario's camera, else birdseye)");
  r->add_option("--frames-dir", ra->frames_dir, "Also write every frame as PNG into this folder");
  r->add_option("--from", ra->from_s,
                "Start the video at this simulated time [s] (default 0): the run is still "
                "simulated from 0, the frames before are skipped");
  r->add_option("--trail", ra->trail_s, "Trail length [s] (default 10)");
  r->add_option("--aa", ra->aa,
                "Anti-aliasing: fxaa (edge filter, default), msaa4 (4x multisampling, slower), "
                "off");
  CLI::Option* msaa_opt =
      r->add_option("--msaa", ra->msaa, "Multisample anti-aliasing samples: N is --aa msaaN, 0 is --aa off");
  CLI::Option* seed_opt = r->add_option("--seed", ra->seed, "Run seed, a whole number from 0 to 2^63-1");
  r->add_option("--set", ra->sets, "Override a scenario key by dotted path (repeatable)");
  r->add_flag("--quiet,-q", ra->quiet, "No progress line");
  r->callback([ra, seed_opt, msaa_opt]() {
    ra->msaa_given = msaa_opt->count() > 0;
    RunRender(*ra, seed_opt);
  });

  auto pa = std::make_shared<PlotArgs>();
  CLI::App* p = app.add_subcommand("plot",
                                   "Draw the figures of a run (from its timeseries.csv), of a compare folder "
                                   "(its runs side by side) or of a sweep folder (against theta_fail) with gnuplot.");
  p->add_option("run_dir", pa->run_dir,
                "Folder written by raven run (timeseries.csv), raven compare (compare.csv), "
                "raven sweep (sweep.json, runs.csv) or raven f16 --series")
      ->required();
  p->add_option("--out", pa->out, "Folder for the figures (default RUN_DIR/plots)");
  p->add_option("--world", pa->world, "Scenario for room and obstacles (default: the one summary.json records)")
      ->transform([](std::string w) { return cli::ResolveWorld(w); }, "", "");
  p->add_option("--set", pa->sets, "Scenario overrides, as for the run (repeatable)");
  p->add_flag("--no-svg", pa->no_svg, "PNG only");
  p->callback([pa]() { RunPlot(*pa); });
}

}  // namespace raven::worlds
