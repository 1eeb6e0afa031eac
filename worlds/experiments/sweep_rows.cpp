// The sweep's rows: runs.csv's columns and CSV, the journal (runs.journal)
// and the text of runs.csv and timing.csv.
#include "worlds/experiments/sweep_rows.h"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "worlds/experiments/internal/sweep_format.h"
#include "worlds/experiments/internal/sweep_journal.h"

namespace raven::worlds {

std::vector<std::string> RunColumns(const SweepDefinition& d) {
  std::vector<std::string> c{"index", "theta_fail_rad", "loss", "combo"};
  for (const auto& a : d.sets) c.push_back("set:" + a.key);
  for (const char* n : {"seed_rep",
                        "seed",
                        "status",
                        "reason",
                        "failure_time_s",
                        "failed_vehicle_down",
                        "collisions",
                        "vehicle_collisions",
                        "obstacle_collisions",
                        "c_pillar",
                        "c_trailing",
                        "c_leading",
                        "c_opposite",
                        "c_other",
                        "c_wall",
                        "first_collision_s",
                        "d_min_m",
                        "d_min_time_s",
                        "tracking_error",
                        "phase_tracking_error",
                        "formation_error",
                        "departure_radius_m",
                        "simulated_s",
                        "state_hash"})
    c.push_back(n);
  return c;
}

// ---------------------------------------------------------------- CSV

std::string CsvLine(const std::vector<std::string>& fields) {
  std::string out;
  for (size_t i = 0; i < fields.size(); ++i) {
    if (i) out += ',';
    const std::string& s = fields[i];
    if (s.find_first_of(",\"\n\r") == std::string::npos) {
      out += s;
    } else {
      out += '"';
      for (char c : s) {
        if (c == '"') out += '"';
        out += (c == '\n' || c == '\r') ? ' ' : c;
      }
      out += '"';
    }
  }
  return out;
}

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool q = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (q) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cur += '"';
        ++i;
      } else if (c == '"') {
        q = false;
      } else {
        cur += c;
      }
    } else if (c == '"') {
      q = true;
    } else if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

namespace internal {

Cols FindCols(const std::vector<std::string>& names) {
  auto at = [&](const std::string& n) {
    const auto it = std::find(names.begin(), names.end(), n);
    return it == names.end() ? -1 : static_cast<int>(it - names.begin());
  };
  Cols c{at("theta_fail_rad"),  at("loss"),
         at("combo"),           at("seed_rep"),
         at("status"),          at("failed_vehicle_down"),
         at("collisions"),      at("c_pillar"),
         at("c_trailing"),      at("c_leading"),
         at("c_opposite"),      at("c_other"),
         at("c_wall"),          at("d_min_m"),
         at("tracking_error"),  at("phase_tracking_error"),
         at("formation_error"), {}};
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i].rfind("set:", 0) == 0) c.sets.push_back(static_cast<int>(i));
  return c;
}

// ---------------------------------------------------------------- journal

SweepRow ParseJournalLine(const std::string& line, size_t ncols, long long size, const std::string& where) {
  std::vector<std::string> f = SplitCsvLine(line);
  if (f.size() != ncols + 1)
    throw std::runtime_error(where + ": a journal line has " + std::to_string(f.size()) + " fields, expected " +
                             std::to_string(ncols + 1));
  SweepRow r;
  char* end = nullptr;
  r.index = std::strtoll(f[0].c_str(), &end, 10);
  if (f[0].empty() || *end || r.index < 0 || r.index >= size)
    throw std::runtime_error(where + ": a journal line has index '" + f[0] + "' outside the grid");
  r.wall_s = NumOr(f.back(), 0.0);
  f.pop_back();
  r.fields = std::move(f);
  return r;
}

Journal ReadJournal(const std::string& path, const SweepDefinition& d) {
  Journal j;
  std::ifstream in(path, std::ios::binary);
  if (!in) return j;
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string all = ss.str();
  const size_t ncols = RunColumns(d).size();
  std::set<long long> seen;
  size_t pos = 0, lineno = 0;
  while (pos < all.size()) {
    const size_t nl = all.find('\n', pos);
    if (nl == std::string::npos) break;  // a torn last line: the mission is re-run
    const std::string line = all.substr(pos, nl - pos);
    ++lineno;
    if (lineno == 1) {
      if (line.rfind(kJournalHeader, 0) != 0) throw std::runtime_error(path + ":1: not a raven sweep journal");
    } else if (!line.empty()) {
      SweepRow r = ParseJournalLine(line, ncols, d.size(), path + ":" + std::to_string(lineno));
      if (seen.insert(r.index).second) j.rows.push_back(std::move(r));
    }
    j.text += line + "\n";
    pos = nl + 1;
  }
  return j;
}

std::string JournalLine(const SweepRow& r) {
  std::vector<std::string> f = r.fields;
  f.push_back(Fmt(r.wall_s, "%.6f"));
  return CsvLine(f) + "\n";
}

RunFiles RunFilesText(const SweepDefinition& d, const std::vector<SweepRow>& rows) {
  RunFiles f{CsvLine(RunColumns(d)) + "\n", "index,wall_s\n"};
  for (const auto& r : rows) {
    f.runs += CsvLine(r.fields) + "\n";
    f.timing += std::to_string(r.index) + "," + Fmt(r.wall_s, "%.6f") + "\n";
  }
  return f;
}

}  // namespace internal
}  // namespace raven::worlds
