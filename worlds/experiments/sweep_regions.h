// The sweep's regions (see sweep.h): per severity, combination and --set
// value, the share of the grid with each class of collision and the arcs of
// theta_fail where they happen (thesis figs. 6-5, 6-6).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "worlds/experiments/sweep_rows.h"

namespace raven::worlds {

// The regions table (figs. 6-5, 6-6) from runs.csv rows.
struct RegionTable {
  std::string csv, markdown;
  nlohmann::json json;
};
RegionTable ComputeRegions(const SweepDefinition& d, const std::vector<SweepRow>& rows);

}  // namespace raven::worlds
