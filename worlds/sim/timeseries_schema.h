// What each column of timeseries.csv is: its unit, frame and meaning. Written
// beside the time series as timeseries.schema.json (and documented in
// docs/REFERENCE.md, "Outputs"), so that a reader of the CSV need not guess.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace raven::worlds {

// {"file": "timeseries.csv", "frames": {...}, "columns": [{"name", "unit",
// "frame", "description"}, ...]}, one entry per column in `columns` (a
// simulation's log_columns()), in order. Throws std::invalid_argument for a
// column it does not know (a new column must be described here).
nlohmann::json TimeseriesSchema(const std::vector<std::string>& columns);

}  // namespace raven::worlds
