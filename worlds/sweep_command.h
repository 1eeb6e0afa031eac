// `raven sweep` (see worlds/sweep.h and worlds/SWEEP.md) and the re-run of
// one of its rows, `raven run WORLD --sweep-point DIR INDEX`.
#pragma once

#include <string>

namespace CLI {
class App;
}

namespace raven::worlds {

void AddSweepCommand(CLI::App& app);

// Re-flies row `index` of the sweep in `dir`, printing the row and whether
// it matches the recorded one. `world` (may be empty) must be the sweep's
// scenario, unchanged. Returns the exit code: 0 same row, 1 differs.
int RunSweepPoint(const std::string& world, const std::string& dir, const std::string& index, const std::string& out_dir);

}  // namespace raven::worlds
