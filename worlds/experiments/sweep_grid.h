// The sweep's grid (see sweep.h): its definition, the decoding of a grid
// index into coordinates and a mission seed, the scenario of one point, and
// the parsers of the command line's axis options.
#pragma once

#include <cstdint>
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
  std::string inner;  // controller type of every vehicle, or the name of a controller of the user's
  bool adaptive_outer = false;
  bool user = false;  // `inner` names one of SweepDefinition::controllers
};

// One --set axis: a scenario key and the values it takes.
struct SweepAxis {
  std::string key;                  // dotted scenario key
  std::vector<std::string> values;  // YAML values
};

// The whole grid and the scenario it is flown on (what sweep.json records).
struct SweepDefinition {
  std::string world_path;          // as given on the command line
  std::string world_text;          // the scenario's content, read once
  std::vector<double> theta_rad;   // failure phases; empty: the scenario's own failure
  std::vector<double> severity;    // loss fractions (0.75: 75% loss); empty: the scenario's
  std::vector<SweepCombo> combos;  // empty: the scenario's own controllers
  std::vector<SweepAxis> sets;     // crossed with everything else
  int seeds = 1;                   // seed replicates per point
  uint64_t seed = 1;               // the sweep's seed
  double after_failure_s = 10.0;   // each mission ends this long after the failure
  // Controllers of the user's, by the inner name their combinations carry
  // ("mylaw-bo"): each mission's vehicles are compiled with the baseline
  // law and flown by `make(i)` (AttachControllers). sweep.json records
  // the names (user_controllers); a resume or a re-run of such a mission
  // needs the same controllers given again.
  std::map<std::string, UserController> controllers;

  long long size() const;
  nlohmann::json to_json() const;
  static SweepDefinition FromJson(const nlohmann::json& j);  // throws std::runtime_error
  std::string world_hash() const;                            // FNV-1a of world_text, hex
};

// The coordinates of one grid index and the seed of its mission.
struct SweepPoint {
  long long index = 0;
  int theta = -1, severity = -1, combo = -1, seed_rep = 0;  // -1: axis absent
  std::vector<int> sets;
  uint64_t mission_seed = 0;
};

// The point at `index`; throws std::out_of_range outside the grid.
SweepPoint DecodePoint(const SweepDefinition& d, long long index);
// The scenario of one grid point (overrides applied, seed set). Throws
// ScenarioError for a point the scenario rejects.
WorldSpec PointSpec(const SweepDefinition& d, const SweepPoint& p);
// The loss (1 - lambda) of the scenario's first failure as text ("%.17g"),
// what a grid without --loss flies; "" when it has none or does not parse.
std::string ScenarioLossText(const SweepDefinition& d);

// One line saying what the sweep flies, axis by axis, and how many missions:
// an axis left out says what the scenario itself gives it (e.g. its own
// failure phase when there is no --theta-fail).
std::string DescribeGrid(const SweepDefinition& d);

// Parsers for the command line; each throws std::invalid_argument with a
// message naming the option.
std::vector<double> ParseThetaList(const std::string& text);     // "a:b:n" or "v1,v2,..."
std::vector<double> ParseSeverityList(const std::string& text);  // "0.75,0.8"
// "all" or "bi-bo,ai-ao,..."; `user`: inner names that are the user's controllers.
std::vector<SweepCombo> ParseCombos(const std::string& text, const std::vector<std::string>& user = {});
SweepAxis ParseSetAxis(const std::string& text);  // "key=v1,v2" (commas inside [] kept)

}  // namespace raven::worlds
