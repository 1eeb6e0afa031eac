// The sweep's rows (see sweep.h): one finished mission as its runs.csv
// fields, the columns, and the CSV helpers.
#pragma once

#include <string>
#include <vector>

#include "worlds/experiments/sweep_grid.h"

namespace raven::worlds {

// One finished mission: its runs.csv fields (text, as written) and timing.
struct SweepRow {
  long long index = 0;
  std::vector<std::string> fields;  // runs.csv columns, in order
  double wall_s = 0.0;
};

// The runs.csv header of a grid (one set:KEY column per --set axis).
std::vector<std::string> RunColumns(const SweepDefinition& d);
// CSV helpers shared with the tests.
std::string CsvLine(const std::vector<std::string>& fields);
std::vector<std::string> SplitCsvLine(const std::string& line);

}  // namespace raven::worlds
