// runs.csv's column positions, the journal (runs.journal) and the files
// written from the rows. Internal: included by worlds/experiments/sweep_*.cpp
// only.
#pragma once

#include <string>
#include <vector>

#include "worlds/experiments/sweep_rows.h"

namespace raven::worlds::internal {

// The journal's first line (followed by the scenario's hash when written).
constexpr const char* kJournalHeader = "# raven sweep journal v1";

// Column positions used by the regions table and the figure.
struct Cols {
  int theta, severity, combo, seed_rep, status, down, collisions, pillar, trailing, leading, opposite, other, wall,
      d_min, tracking, phase_tracking, formation;
  std::vector<int> sets;
};
Cols FindCols(const std::vector<std::string>& names);

// The rows of a journal as read.
struct Journal {
  std::vector<SweepRow> rows;  // complete lines, first occurrence of each index
  std::string text;            // the complete lines as read (for rewriting)
};
// One journal line (runs.csv fields then wall time); `where` names it in errors.
SweepRow ParseJournalLine(const std::string& line, size_t ncols, long long size, const std::string& where);
// The journal at `path` (none: no rows); a torn last line is dropped.
Journal ReadJournal(const std::string& path, const SweepDefinition& d);
// The journal line of a row, with its newline.
std::string JournalLine(const SweepRow& r);

// runs.csv and timing.csv of the rows (sorted by index) as text.
struct RunFiles {
  std::string runs, timing;
};
RunFiles RunFilesText(const SweepDefinition& d, const std::vector<SweepRow>& rows);

}  // namespace raven::worlds::internal
