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
#include "worlds/sim/mission_renderer.h"
#include "worlds/sim/simulation.h"

namespace raven::worlds {
namespace {

using cli::Fail;
using Tiles = std::vector<std::vector<render::Image>>;  // per run, its frames in order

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
  static const std::vector<std::string> known = {"baseline", "mrac", "cmrac", "apc", "bgf", "capc", "tdr"};
  std::vector<std::string> inner;
  std::stringstream ss(list);
  for (std::string item; std::getline(ss, item, ',');) {
    if (std::find(known.begin(), known.end(), item) == known.end())
      Fail("--inner: unknown inner loop '" + item + "' (known: baseline, mrac, cmrac, apc, bgf, capc, tdr)", 2);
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

// Checks --size and --render before any simulation time is spent, then has
// run k render its tiles (one grid cell of the video) into (*tiles)[k].
void RecordTiles(const CompareArgs& a, CompareOptions* co, Tiles* tiles) {
  int W = 0, H = 0;
  cli::ParseSize(a.size, "--size", &W, &H);
  if (W <= 0 || H <= 0 || W % 4 || H % 4 || W > 8192 || H > 8192)
    Fail("--size: expected WIDTHxHEIGHT, both multiples of 4 from 4 to 8192, got '" + a.size + "'", 2);
  if (const std::string bad = engine::CheckWritableFile(a.render, "--render"); !bad.empty()) Fail(bad, 2);
  const size_t n = co->inner.size() * std::max<size_t>(1, co->outer.size());
  tiles->resize(n);
  auto renderers = std::make_shared<std::vector<std::unique_ptr<MissionRenderer>>>(n);
  co->make_observer = [tiles, renderers, W, H, n](size_t k, const WorldSpec& spec, const std::string& label) {
    RenderOptions ro;
    const int cols = n > 1 ? 2 : 1, rows = static_cast<int>((n + 1) / 2);
    ro.width = W / cols;
    ro.height = H / rows;
    ro.width -= ro.width % 2;
    ro.height -= ro.height % 2;
    ro.overlay = {"run: " + label};
    const std::string bad = ValidateRenderOptions(spec, ro);
    if (!bad.empty()) throw std::runtime_error(bad);
    (*renderers)[k] = std::make_unique<MissionRenderer>(spec, ro);
    MissionRenderer* mr = (*renderers)[k].get();
    std::vector<render::Image>* out = &(*tiles)[k];
    return std::function<void(const Simulation&)>([mr, out](const Simulation& sim) {
      if (const render::Image* img = mr->observe(sim)) out->push_back(*img);
    });
  };
}

// Composes the runs' tiles two columns wide, synchronised on the failure,
// into the video at `path`. Every panel plays to its own end (a crash late in
// one run is shown even if another run's tiles run out first), then holds
// its last frame, dimmed and marked "ended at T s", until the longest ends.
void WriteCompareVideo(const std::string& path, const Tiles& tiles, const CompareResult& r) {
  std::vector<size_t> counts;
  for (const auto& t : tiles) counts.push_back(t.size());
  const CompareVideoPlan plan = PlanCompareVideo(r, counts, RenderOptions{}.fps);
  const size_t frames = plan.frames;
  const int cols = tiles.size() > 1 ? 2 : 1;
  // The held last frame of each run.
  std::vector<render::Image> held(tiles.size());
  for (size_t k = 0; k < tiles.size(); ++k) {
    held[k] = tiles[k].back();
    render::MarkHeld(held[k], "ended at " + engine::Fixed(r.runs[k].simulated_s, 2) + " s");
  }
  std::vector<const render::Image*> first;
  for (const auto& t : tiles) first.push_back(&t[0]);
  const render::Image probe = render::ComposeGrid(first, cols);
  render::VideoOptions vo;
  vo.width = probe.width;
  vo.height = probe.height;
  render::VideoEncoder enc(path, vo);
  const int border = std::max(2, 2 * (probe.height / 720));
  for (size_t f = 0; f < frames; ++f) {
    std::vector<const render::Image*> row;
    for (size_t k = 0; k < tiles.size(); ++k) {
      bool ended = false;
      const size_t i = plan.tile(k, f, &ended);
      row.push_back(ended ? &held[k] : &tiles[k][i]);
    }
    enc.write(render::ComposeGrid(row, cols, tiles.size() > 1 ? border : 0));
  }
  enc.finish();
  std::printf("wrote %s (%zu frames, %dx%d, runs side by side, synchronised on the failure; each plays to its own "
              "end)\n",
              path.c_str(), frames, probe.width, probe.height);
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
  Tiles tiles;  // kept in memory, composed into one video at the end
  if (!a.render.empty()) RecordTiles(a, &co, &tiles);  // its options checked before the output folder is made
  if (const std::string bad = cli::CheckOutDir(co.out_dir); !bad.empty()) Fail(bad, 2);
  const CompareResult r = RunCompare(a.world, co);
  std::printf("%s", CompareMarkdown(r).c_str());
  if (!a.render.empty()) WriteCompareVideo(a.render, tiles, r);
  std::printf("wrote %s/compare.csv, %s/compare.md and a folder per run\n", co.out_dir.c_str(), co.out_dir.c_str());
  ReportFaults(r);
}

}  // namespace

void AddCompareCommand(CLI::App& app, const std::vector<std::string>& command) {
  auto a = std::make_shared<CompareArgs>();
  a->command = command;
  CLI::App* compare = app.add_subcommand("compare", "Fly a scenario once per inner loop and tabulate the figures side by side.");
  compare->add_option("world", a->world, "Scenario file (YAML)")->required();
  compare->add_option("--inner", a->inner, "Comma-separated inner loops (baseline, mrac, cmrac, apc, bgf, capc, tdr)")
      ->capture_default_str();
  compare->add_option("--out", a->out_dir, "Output folder (default: out/<scenario>_compare): a folder per run, "
                                           "compare.csv and compare.md");
  compare->add_option("--outer", a->outer, "Comma-separated outer loops for formation worlds (baseline, adaptive), "
                                           "crossed with --inner");
  CLI::Option* seed_opt = compare->add_option("--seed", a->seed, "Run seed for every run, 0 to 2^63-1 (overrides the scenario's)");
  compare->add_option("--set", a->sets, "Override a scenario key in every run (repeatable)");
  compare->add_flag("--quiet,-q", a->quiet, "No progress lines");
  compare->add_option("--render", a->render, "Also write one video with the runs side by side (2 columns), "
                                             "synchronised on the failure: MP4 (H.264), a name ending in .mp4 "
                                             "such as compare.mp4 (another extension is refused); each panel "
                                             "plays to its own end, then holds its last frame marked 'ended at T s'");
  compare->add_option("--size", a->size, "Size of that video, WIDTHxHEIGHT (default 1280x720)");
  compare->callback([a, seed_opt]() { RunCompareCommand(*a, *seed_opt); });
}

}  // namespace raven::worlds
