// `raven sweep`: one scenario flown over a grid of failure phases,
// severities, inner/outer loop combinations, scenario overrides and seeds
// (thesis figs. 6-5 and 6-6), on all cores and, under mpirun, on all ranks.
//
// A grid point is identified by its index alone. Its coordinates decode from
// the index (theta fastest, then severity, combination, each --set axis in
// order, seed replicate slowest) and its mission seed comes from the sweep's
// seed and those coordinates, never from the order of execution, so
// runs.csv is the same however the work is split. The combination is left
// out of the mission seed: the four loop combinations at one point see the
// same noise (common random numbers), which is what a comparison wants.
//
// Files in the sweep folder:
//   sweep.json     the grid definition, the scenario's text and hash, build
//   runs.journal   one line per finished mission, appended as each finishes
//                  (what --resume reads; a torn last line is dropped)
//   runs.csv       every mission sorted by index (no timing: byte-identical
//                  across thread counts, ranks and resumes)
//   timing.csv     index, wall time per mission
//   regions.csv    per severity, combination and --set value: the share of
//   regions.md     the grid with each class of collision and the arcs of
//                  theta_fail where they happen
//   summary.json   totals, missions per second, failed missions
//
// The parts, one header each: sweep_grid.h (the definition, DecodePoint,
// PointSpec), sweep_rows.h (a mission's row, its columns, CSV),
// sweep_point.h (RunPoint, RerunPoint), sweep_regions.h (ComputeRegions)
// and sweep_runner.h (RunSweep).
#pragma once

#include "worlds/experiments/sweep_grid.h"
#include "worlds/experiments/sweep_point.h"
#include "worlds/experiments/sweep_regions.h"
#include "worlds/experiments/sweep_rows.h"
#include "worlds/experiments/sweep_runner.h"
