// One grid point of a sweep (see sweep.h) flown as a mission: the row it
// gives, and the re-run of a row of a sweep folder.
#pragma once

#include <string>
#include <vector>

#include "worlds/experiments/sweep_rows.h"
#include "worlds/sim/simulation.h"

namespace raven::worlds {

// Hands every vehicle of a mission's simulation to the user's controller
// when grid point `index`'s combination names one (SweepDefinition::
// controllers); throws std::runtime_error when it is not given.
void AttachControllers(const SweepDefinition& d, long long index, Simulation& sim);

// Flies one grid point; never throws for a failing mission (its status and
// reason say what happened). With extra.out_dir set the mission also writes
// its time series and summary there (the row is the same).
SweepRow RunPoint(const SweepDefinition& d, long long index, const RunOptions& extra = {});

// The row of grid point `index` from its flown mission's summary (`seed`:
// the mission's, named in a numerical fault's reason).
SweepRow OutcomeRow(const SweepDefinition& d, long long index, const RunSummary& s, uint64_t seed);

// The row of a mission that gave no outcome: its coordinates and seeds,
// status "error" and `why` (newlines made spaces) as its reason.
// The first fields of index's row (index, theta_fail_rad, loss, combo, the
// set axes, seed_rep, seed), as the grid defines them: what a journal's
// row must hold to be that point's.
std::vector<std::string> PointCoordinates(const SweepDefinition& d, long long index);

SweepRow ErrorRow(const SweepDefinition& d, long long index, std::string why);

// Re-flies one row of a finished (or partial) sweep in folder `dir`; writes
// its time series to out_dir if set. Returns the row; `recorded` gets the
// sweep's row for that index if it has one (empty otherwise).
SweepRow RerunPoint(const std::string& dir, long long index, const std::string& out_dir,
                    std::vector<std::string>* recorded, SweepDefinition* def = nullptr);

}  // namespace raven::worlds
