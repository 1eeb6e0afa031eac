// `raven compare`: fly a scenario once per inner (and outer) loop, print the
// table, and optionally one video of the runs side by side, synchronised on
// the failure.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "engine/format.h"
#include "engine/log.h"
#include "render/renderer.h"
#include "render/video.h"
#include "worlds/cli/commands.h"
#include "worlds/cli/internal/common.h"
#include "worlds/experiments/compare.h"
#include "worlds/mission_render/mission_renderer.h"
#include "worlds/sim/simulation.h"

namespace raven::worlds {
namespace {

using cli::Fail;

struct CompareArgs {
  std::string world, inner = "baseline,mrac,cmrac", out_dir, outer;
  std::vector<std::string> sets;
  std::string seed;  // --seed, parsed by cli::ParseSeed
  bool quiet = false;
  std::string render, size = "1280x720";
  std::vector<std::string> command;  // argv, recorded in every run's summary.json
};

// --inner: a comma list of known inner loops, at least one.
std::vector<std::string> ParseInnerLoops(const std::string& list) {
  static const std::vector<std::string> known = {"baseline", "mrac", "cmrac", "apc", "bgf", "capc", "tdr", "ftc"};
  std::vector<std::string> inner;
  std::stringstream ss(list);
  for (std::string item; std::getline(ss, item, ',');) {
    if (std::find(known.begin(), known.end(), item) == known.end())
      Fail("--inner: unknown inner loop '" + item + "' (known: baseline, mrac, cmrac, apc, bgf, capc, tdr, ftc)", 2);
    // Each run has its folder, named for its loop: one loop twice would write both runs into one.
    if (std::find(inner.begin(), inner.end(), item) != inner.end())
      Fail("--inner: '" + item + "' is listed twice (each loop is flown once, into a folder named for it)", 2);
    inner.push_back(item);
  }
  if (inner.empty()) Fail("--inner: give at least one inner loop", 2);
  return inner;
}

// --outer: a comma list of baseline and adaptive, possibly empty.
std::vector<std::string> ParseOuterLoops(const std::string& list) {
  std::vector<std::string> outer;
  std::stringstream so(list);
  for (std::string item; std::getline(so, item, ',');) {
    if (item != "baseline" && item != "adaptive")
      Fail("--outer: unknown outer loop '" + item + "' (known: baseline, adaptive)", 2);
    if (std::find(outer.begin(), outer.end(), item) != outer.end())
      Fail("--outer: '" + item + "' is listed twice (each loop is flown once, into a folder named for it)", 2);
    outer.push_back(item);
  }
  return outer;
}

// What the video of a comparison needs from each run: its scenario (as
// flown) and its tile's render options. Filled while the runs fly; the video
// is rendered afterwards by flying each run again (see WriteCompareVideo).
struct VideoRuns {
  std::vector<WorldSpec> specs;
  std::vector<RenderOptions> opts;
};

// Checks --size and --render before any simulation time is spent, then has
// run k check and keep its tile's render options (one grid cell of the video)
// in *v when it starts. Nothing is rendered while the runs fly.
void PrepareVideo(const CompareArgs& a, CompareOptions* co, const std::shared_ptr<VideoRuns>& v) {
  int W = 0, H = 0;
  cli::ParseSize(a.size, "--size", &W, &H);
  if (W <= 0 || H <= 0 || W % 4 || H % 4 || W > 8192 || H > 8192)
    Fail("--size: expected WIDTHxHEIGHT, both multiples of 4 from 4 to 8192, got '" + a.size + "'", 2);
  if (const std::string bad = engine::CheckWritableFile(a.render, "--render"); !bad.empty()) Fail(bad, 2);
  if (const std::string busy = engine::LockOutputFile(a.render); !busy.empty()) Fail("--render: " + busy, 2);
  const size_t n = co->inner.size() * std::max<size_t>(1, co->outer.size());
  v->specs.resize(n);
  v->opts.resize(n);
  co->make_observer = [v, W, H, n](size_t k, const WorldSpec& spec, const std::string& label) {
    RenderOptions ro;
    const int cols = n > 1 ? 2 : 1, rows = static_cast<int>((n + 1) / 2);
    ro.width = W / cols;
    ro.height = H / rows;
    ro.width -= ro.width % 2;
    ro.height -= ro.height % 2;
    ro.overlay = {"run: " + label};
    const std::string bad = ValidateRenderOptions(spec, ro);
    if (!bad.empty()) throw std::runtime_error(bad);
    v->specs[k] = spec;
    v->opts[k] = ro;
    return std::function<void(const Simulation&)>();  // no observer: the first flight renders nothing
  };
}

// One run flown again for the video, a tile at a time.
struct Replay {
  std::unique_ptr<Simulation> sim;
  std::unique_ptr<MissionRenderer> mr;
  double end_s = 0.0;                   // where the first flight ended
  const render::Image* last = nullptr;  // its latest tile (the renderer's, valid until the next)
  bool ended = false;
  render::Image held;  // the last tile, marked as ended

  // Steps until the next tile is rendered (true) or the run has reached
  // where its first flight ended (false), observing as Simulation::run does.
  bool Next() {
    const long long before = mr->frames();
    while (mr->frames() == before) {
      if (sim->fault() || sim->time_s() >= end_s - 0.5 * sim->spec().dt_s) return false;
      sim->step();
      if (sim->fault()) return false;  // run() observes no step that faulted
      if (const render::Image* img = mr->observe(*sim)) last = img;
    }
    return true;
  }
};

// Writes the video at `path`: the runs' tiles two columns wide, synchronised
// on the failure. Every panel plays to its own end (a crash late in one run is
// shown even if another run's tiles run out first), then holds its last
// frame, dimmed and marked "ended at T s", until the longest ends.
//
// The tiles are streamed, not kept: each run is flown again (the same
// scenario and seed give the same flight; its final state hash is checked
// against the first flight's) in lockstep with the others, and each output
// frame is composed and sent to ffmpeg as soon as its tiles are drawn, so
// memory does not grow with the mission's length. A run whose failure comes
// later than the earliest run's starts drawing at the frame that lines the
// failures up (RenderOptions::from_s), its trails still grown from t = 0.
void WriteCompareVideo(const std::string& path, const VideoRuns& v, const CompareResult& r, bool progress) {
  const size_t n = v.specs.size();
  const double fps = RenderOptions{}.fps;
  std::vector<size_t> expected(n);  // tiles from t = 0 to each run's end, one every 1/fps
  for (size_t k = 0; k < n; ++k) expected[k] = static_cast<size_t>(std::floor(r.runs[k].simulated_s * fps + 1e-6)) + 1;
  const CompareVideoPlan plan = PlanCompareVideo(r, expected, fps);
  std::vector<Replay> runs(n);
  for (size_t k = 0; k < n; ++k) {
    RenderOptions ro = v.opts[k];
    ro.fps = fps;
    ro.from_s = static_cast<double>(plan.shift[k]) / fps;
    runs[k].sim = std::make_unique<Simulation>(v.specs[k]);
    runs[k].mr = std::make_unique<MissionRenderer>(v.specs[k], ro);
    runs[k].end_s = r.runs[k].simulated_s;
    if (const render::Image* img = runs[k].mr->observe(*runs[k].sim))
      runs[k].last = img;  // as run() does before the first step
  }
  const int cols = n > 1 ? 2 : 1;
  std::unique_ptr<render::VideoEncoder> enc;
  int border = 0, width = 0, height = 0;
  size_t frames = 0;
  for (;; ++frames) {
    bool any = false;
    for (size_t k = 0; k < n; ++k) {
      Replay& run = runs[k];
      if (run.ended) continue;
      // Frame 0 of a run was drawn by the observe() before its first step
      // (unless it starts later, from_s); every later frame needs the next tile.
      const bool have = frames == 0 && run.mr->frames() == 1 ? true : run.Next();
      if (have) {
        any = true;
        continue;
      }
      run.ended = true;
      if (!run.last) throw std::runtime_error("compare --render: run " + r.labels[k] + " drew no frame");
      run.held = *run.last;
      render::MarkHeld(run.held, "ended at " + engine::Fixed(r.runs[k].simulated_s, 2) + " s");
      if (run.sim->state_hash() != r.runs[k].state_hash)
        throw std::runtime_error("compare --render: run " + r.labels[k] + " flown again for the video ended in state " +
                                 run.sim->state_hash() + ", not " + r.runs[k].state_hash +
                                 " as it did the first time; the video would not show the tabulated run");
    }
    if (!any) break;
    std::vector<const render::Image*> tiles;
    for (const Replay& run : runs) tiles.push_back(run.ended ? &run.held : run.last);
    if (!enc) {
      const render::Image probe = render::ComposeGrid(tiles, cols);
      width = probe.width;
      height = probe.height;
      border = n > 1 ? std::max(2, 2 * (height / 720)) : 0;
      render::VideoOptions vo;
      vo.width = width;
      vo.height = height;
      enc = std::make_unique<render::VideoEncoder>(path, vo);
    }
    enc->write(render::ComposeGrid(tiles, cols, border));
    if (progress && frames % 150 == 0)
      std::fprintf(stderr, "compare: video frame %zu of about %zu\n", frames, plan.frames);
  }
  if (!enc) throw std::runtime_error("compare --render: no frame to write");
  enc->finish();
  std::printf(
      "wrote %s (%zu frames, %dx%d, runs side by side, synchronised on the failure; each plays to its own "
      "end)\n",
      path.c_str(), frames, width, height);
}

// A run the watchdog stopped is a failed run of the comparison: one line each, exit 3.
void ReportFaults(const CompareResult& r) {
  int faults = 0;
  for (size_t k = 0; k < r.runs.size(); ++k) {
    if (!r.runs[k].fault) continue;
    ++faults;
    std::fprintf(stderr, "raven: numerical fault in run %s: %s, seed %llu; see its fault.json\n", r.labels[k].c_str(),
                 r.runs[k].fault->describe().c_str(), static_cast<unsigned long long>(r.runs[k].seed));
  }
  if (faults > 0) throw CLI::RuntimeError(3);
}

void RunCompareCommand(const CompareArgs& a, const CLI::Option& seed_opt) {
  if (!a.render.empty()) cli::CheckVideoName(a.render, "--render");
  CompareOptions co;
  co.inner = ParseInnerLoops(a.inner);
  const std::optional<uint64_t> seed = cli::GivenSeed(seed_opt, a.seed);
  co.outer = ParseOuterLoops(a.outer);
  co.seed = seed ? static_cast<long long>(*seed) : -1;  // at most kMaxSeed: a long long
  co.sets = a.sets;
  co.progress = !a.quiet;
  co.command = a.command;
  co.out_dir = a.out_dir.empty() ? cli::DefaultOutDir(a.world) + "_compare" : a.out_dir;
  auto video = std::make_shared<VideoRuns>();
  if (!a.render.empty()) {  // its options checked before the output folder is made, and that folder's possibility
    if (const std::string bad = cli::CheckDirCanBeMade(co.out_dir, "--out"); !bad.empty()) Fail(bad, 2);
    PrepareVideo(a, &co, video);
  }
  if (const std::string bad = cli::CheckOutDir(co.out_dir, "compare"); !bad.empty()) Fail(bad, 2);
  const CompareResult r = RunCompare(a.world, co);
  std::printf("%s", CompareMarkdown(r).c_str());
  if (!a.render.empty()) WriteCompareVideo(a.render, *video, r, !a.quiet);
  std::printf("wrote %s/compare.csv, %s/compare.md and a folder per run\n", co.out_dir.c_str(), co.out_dir.c_str());
  ReportFaults(r);
}

}  // namespace

void AddCompareCommand(CLI::App& app, const std::vector<std::string>& command) {
  auto a = std::make_shared<CompareArgs>();
  a->command = command;
  CLI::App* compare =
      app.add_subcommand("compare", "Fly a scenario once per inner loop and tabulate the figures side by side.");
  compare
      ->add_option("world", a->world, "Scenario file (YAML), or a built-in world's name (default, circle_pillar, ...)")
      ->required()
      ->transform([](std::string w) { return cli::ResolveWorld(w); }, "", "");
  compare
      ->add_option("--inner", a->inner, "Comma-separated inner loops (baseline, mrac, cmrac, apc, bgf, capc, tdr, ftc)")
      ->capture_default_str();
  compare->add_option("--out", a->out_dir,
                      "Output folder (default: out/<scenario>_compare): a folder per run, "
                      "compare.csv and compare.md");
  compare->add_option("--outer", a->outer,
                      "Comma-separated outer loops for formation worlds (baseline, adaptive), "
                      "crossed with --inner");
  CLI::Option* seed_opt =
      compare->add_option("--seed", a->seed, "Run seed for every run, 0 to 2^63-1 (overrides the scenario's)");
  compare->add_option("--set", a->sets, "Override a scenario key in every run (repeatable)");
  compare->add_flag("--quiet,-q", a->quiet, "No progress lines");
  compare->add_option("--render", a->render,
                      "Also write one video with the runs side by side (2 columns), "
                      "synchronised on the failure: MP4 (H.264), a name ending in .mp4 "
                      "such as compare.mp4 (another extension is refused); each panel "
                      "plays to its own end, then holds its last frame marked 'ended at T s'");
  compare->add_option("--size", a->size, "Size of that video, WIDTHxHEIGHT (default 1280x720)");
  compare->callback([a, seed_opt]() { RunCompareCommand(*a, *seed_opt); });
}

}  // namespace raven::worlds
