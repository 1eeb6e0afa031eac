// Reproducing a run from its summary.json alone: the summary records the
// scenario's text, its --set overrides and the seed, so the spec can be
// rebuilt exactly (`raven run out/x/summary.json`).
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "worlds/scenario/scenario.h"

namespace raven::worlds {

struct RecordedRun {
  WorldSpec spec;          // the scenario with its overrides, under the recorded seed
  std::string state_hash;  // the final state hash the summary recorded
  std::string build;       // the build that wrote it
  long long steps = 0;     // steps it ran (fewer than the duration's after a fault)
  nlohmann::json summary;  // the whole summary as recorded
};

// Where a run's summary differs from the recorded one ("" if nowhere): the
// first path (`vehicles.0.flight.rms_error_m`) and both values. Every field
// counts (figures, events, collisions, steps, the resolved scenario) except
// what describes the machine and the invocation rather than the run:
// wall_s, realtime_factor, command and build.
std::string SummaryDifference(const nlohmann::json& recorded, const nlohmann::json& now);

// Reads a summary.json written by Simulation::run; a file that is not one
// is a ScenarioError "file:line:col: error: field: ...".
RecordedRun LoadRunSummary(const std::string& path);

// True if `path` names a run summary rather than a scenario (ends in .json).
bool IsRunSummary(const std::string& path);

}  // namespace raven::worlds
