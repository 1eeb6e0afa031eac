// Reproducing a run from its summary.json alone: the summary records the
// scenario's text, its --set overrides and the seed, so the spec can be
// rebuilt exactly (`raven run out/x/summary.json`).
#pragma once

#include <string>

#include "worlds/scenario/scenario.h"

namespace raven::worlds {

struct RecordedRun {
  WorldSpec spec;          // the scenario with its overrides, under the recorded seed
  std::string state_hash;  // the final state hash the summary recorded
  std::string build;       // the build that wrote it
  long long steps = 0;     // steps it ran (fewer than the duration's after a fault)
};

// Reads a summary.json written by Simulation::run; a file that is not one
// is a ScenarioError "file:line:col: error: field: ...".
RecordedRun LoadRunSummary(const std::string& path);

// True if `path` names a run summary rather than a scenario (ends in .json).
bool IsRunSummary(const std::string& path);

}  // namespace raven::worlds
