// `raven plot` of the folders that hold more than one run: a `raven compare`
// folder (compare.csv and a folder per run) and a `raven sweep` folder
// (sweep.json and runs.csv); and the scenario a run folder records, for its
// room and obstacles.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "worlds/scenario/scenario.h"

namespace raven::worlds {

bool IsCompareFolder(const std::string& dir);  // holds compare.csv
bool IsSweepFolder(const std::string& dir);    // holds sweep.json and runs.csv

// The scenario a run's summary.json records: its source file when that is
// still there and still has the recorded content hash, else the recorded
// scenario_text (with the recorded overrides), so the figures of a run have
// its room and obstacles from whatever folder `raven plot` is run.
// Nothing (and *why says why) when the summary is missing or holds neither.
std::optional<WorldSpec> RecordedScenario(const std::string& run_dir, std::string* why);

// compare_trajectories.png, compare_time.png, compare_figures.png (and their
// scripts) into out_dir (default DIR/plots). `shapes`: the scenario for the
// room and obstacles (nullptr: the first run's recorded one). Returns the
// figures written; throws std::runtime_error.
std::vector<std::string> PlotCompareFolder(const std::string& dir, const std::string& out_dir, const WorldSpec* shapes);

// sweep_curves.png (d_min, departure radius and collision class against
// theta_fail) and regions.png (the rings of figs. 6-5/6-6) into out_dir
// (default DIR/plots). Returns the files written; throws std::runtime_error.
std::vector<std::string> PlotSweepFolder(const std::string& dir, const std::string& out_dir);

}  // namespace raven::worlds
