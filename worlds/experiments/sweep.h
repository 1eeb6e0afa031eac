// `raven sweep`: one scenario flown over a grid of failure phases,
// severities, inner/outer loop combinations, scenario overrides and seeds
// (thesis figs. 6-5 and 6-6), on all cores and, under mpirun, on all ranks.
//
// A grid point is identified by its index alone. Its coordinates decode from
// the index (theta fastest, then severity, combination, each --set axis in
// order, seed replicate slowest) and its mission seed comes from the sweep's
// seed and those coordinates, never from the order of execution, so
// runs.csv is the same however the work is split. The combination is left
// out of the mission seed: the four loop combinations at one point see the
// same noise (common random numbers), which is what a comparison wants.
//
// Files in the sweep folder:
//   sweep.json     the grid definition, the scenario's text and hash, build
//   runs.journal   one line per finished mission, appended as each finishes
//                  (what --resume reads; a torn last line is dropped)
//   runs.csv       every mission sorted by index (no timing: byte-identical
//                  across thread counts, ranks and resumes)
//   timing.csv     index, wall time per mission
//   regions.csv    per severity, combination and --set value: the share of
//   regions.md     the grid with each class of collision and the arcs of
//                  theta_fail where they happen
//   summary.json   totals, missions per second, failed missions
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "worlds/scenario/scenario.h"
#include "worlds/sim/simulation.h"

namespace raven::worlds {

// An inner/outer loop pair, e.g. "bi-bo" (baseline inner, baseline outer)
// or "ai-ao" (adaptive: MRAC inner, adaptive outer); "cmrac-ao" names the
// inner law outright.
struct SweepCombo {
  std::string label;  // as written: bi-bo, ai-ao, cmrac-bo, ...
  std::string inner;  // controller type of every vehicle
  bool adaptive_outer = false;
};

struct SweepAxis {
  std::string key;                  // dotted scenario key
  std::vector<std::string> values;  // YAML values
};

struct SweepDefinition {
  std::string world_path;           // as given on the command line
  std::string world_text;           // the scenario's content, read once
  std::vector<double> theta_rad;    // failure phases; empty: the scenario's own failure
  std::vector<double> severity;     // loss fractions (0.75: 75% loss); empty: the scenario's
  std::vector<SweepCombo> combos;   // empty: the scenario's own controllers
  std::vector<SweepAxis> sets;      // crossed with everything else
  int seeds = 1;                    // seed replicates per point
  uint64_t seed = 1;                // the sweep's seed
  double after_failure_s = 10.0;    // each mission ends this long after the failure

  long long size() const;
  nlohmann::json to_json() const;
  static SweepDefinition FromJson(const nlohmann::json& j);  // throws std::runtime_error
  std::string world_hash() const;   // FNV-1a of world_text, hex
};

struct SweepPoint {
  long long index = 0;
  int theta = -1, severity = -1, combo = -1, seed_rep = 0;  // -1: axis absent
  std::vector<int> sets;
  uint64_t mission_seed = 0;
};

SweepPoint DecodePoint(const SweepDefinition& d, long long index);
// The scenario of one grid point (overrides applied, seed set). Throws
// ScenarioError for a point the scenario rejects.
WorldSpec PointSpec(const SweepDefinition& d, const SweepPoint& p);

// Parsers for the command line; each throws std::invalid_argument with a
// message naming the option.
std::vector<double> ParseThetaList(const std::string& text);     // "a:b:n" or "v1,v2,..."
std::vector<double> ParseSeverityList(const std::string& text);  // "0.75,0.8"
std::vector<SweepCombo> ParseCombos(const std::string& text);    // "all" or "bi-bo,ai-ao,..."
SweepAxis ParseSetAxis(const std::string& text);                  // "key=v1,v2" (commas inside [] kept)

// One finished mission: its runs.csv fields (text, as written) and timing.
struct SweepRow {
  long long index = 0;
  std::vector<std::string> fields;  // runs.csv columns, in order
  double wall_s = 0.0;
};

std::vector<std::string> RunColumns(const SweepDefinition& d);
// Flies one grid point; never throws for a failing mission (its status and
// reason say what happened). With extra.out_dir set the mission also writes
// its time series and summary there (the row is the same).
SweepRow RunPoint(const SweepDefinition& d, long long index, const RunOptions& extra = {});

struct SweepOptions {
  std::string out_dir;
  int jobs = 0;            // threads; 0: all cores (divided among the MPI ranks of a machine)
  bool resume = false;
  bool progress = true;
  bool plots = true;       // regions.png (gnuplot) when available
  // Called on rank 0 for every finished row (tests use it to stop a sweep).
  std::function<void(const SweepRow&)> on_row;
};

struct SweepResult {
  long long total = 0, ran = 0, reused = 0, failed = 0;
  double wall_s = 0.0;
  double simulated_s = 0.0;  // of the missions this call ran
  std::vector<std::string> failures;  // "index: reason"
  std::string regions_md;
  bool is_rank0 = true;
  int status = 0;            // exit code: 0 all ok, 1 some mission failed, 2 bad input (other ranks)
  std::vector<std::string> plot;  // figures written
  std::string plot_error;    // why there is no figure (gnuplot missing or failed)
};

// Runs (or resumes) a sweep. Throws std::runtime_error for a folder that
// cannot be used; failing missions are rows, not exceptions.
SweepResult RunSweep(const SweepDefinition& d, const SweepOptions& o);

// Re-flies one row of a finished (or partial) sweep in folder `dir`; writes
// its time series to out_dir if set. Returns the row; `recorded` gets the
// sweep's row for that index if it has one (empty otherwise).
SweepRow RerunPoint(const std::string& dir, long long index, const std::string& out_dir,
                    std::vector<std::string>* recorded, SweepDefinition* def = nullptr);

// The regions table (figs. 6-5, 6-6) from runs.csv rows.
struct RegionTable {
  std::string csv, markdown;
  nlohmann::json json;
};
RegionTable ComputeRegions(const SweepDefinition& d, const std::vector<SweepRow>& rows);

// CSV helpers shared with the tests.
std::string CsvLine(const std::vector<std::string>& fields);
std::vector<std::string> SplitCsvLine(const std::string& line);

}  // namespace raven::worlds
