// `raven compare`: one scenario flown once per inner loop, the figures of
// each run side by side (printed, and written as CSV and Markdown).
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "worlds/sim/simulation.h"

namespace raven::worlds {

struct CompareOptions {
  std::vector<std::string> inner = {"baseline", "mrac", "cmrac"};  // laws to fly
  std::vector<std::string> outer;    // "baseline", "adaptive": crossed with `inner` (formation worlds)
  std::vector<std::string> sets;     // --set overrides applied to every run
  std::string out_dir;               // one sub-folder per run, plus compare.csv / compare.md
  long long seed = -1;               // >= 0: override the scenario's seed
  std::vector<std::string> command;  // the command line, recorded in every run's summary.json
  bool progress = true;
  // Optional: an observer per run (e.g. a renderer), made before the run starts.
  std::function<std::function<void(const Simulation&)>(size_t run, const WorldSpec& spec, const std::string& label)>
      make_observer;
  // Controllers of the user's, by the name they take in `inner`: such a run
  // flies every vehicle with the controller `make(vehicle)` returns, at
  // `level` (Simulation::set_controller). The scenario's vehicles are
  // compiled with the baseline law (what kPosition's setpoints fly).
  using UserController = worlds::UserController;
  std::map<std::string, UserController> controllers;
};

struct CompareResult {
  std::string scenario;
  std::vector<std::string> labels;  // one per run
  std::vector<RunSummary> runs;
  int vehicle = 0;  // the vehicle whose figures are tabulated
};

// Loads and validates every variant before flying any (a bad one fails
// before simulation time is spent), then flies them in turn.
CompareResult RunCompare(const std::string& world, const CompareOptions& opts);

// The frames of `raven compare --render`'s video. Run k rendered
// `tiles[k]` frames (one every 1/fps of simulated time from t = 0, up to
// the end of its run). Each run skips `shift[k]` tiles at its start, so that
// its first failure falls on the same output frame as the earliest one (a
// run without a failure skips none). Every run then plays to its own end
// and holds its last tile, marked as ended, until the last run has ended.
struct CompareVideoPlan {
  std::vector<size_t> tiles, shift;
  size_t frames = 0;  // output frames
  // The tile of run k shown at output frame f; *held tells whether the run
  // has ended by then (the tile is then its last, held).
  size_t tile(size_t k, size_t f, bool* held) const;
};
CompareVideoPlan PlanCompareVideo(const CompareResult& r, const std::vector<size_t>& tiles, double fps);

// The table as Markdown (rows: figures, columns: runs) and as CSV.
std::string CompareMarkdown(const CompareResult& r);
std::string CompareCsv(const CompareResult& r);

}  // namespace raven::worlds
