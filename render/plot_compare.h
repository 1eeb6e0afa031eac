// Figures that compare runs: the runs of a `raven compare` folder side by
// side (trajectories from above, d_min(t) and the tracked vehicle's error
// overlaid, the table's figures as bars), and the points of a theta_fail
// sweep as curves against theta_fail (d_min, departure radius, collision
// class; one curve per inner/outer pair, one column per loss). Drawn by
// gnuplot (pngcairo) from generated scripts kept beside the figures.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "render/plot.h"

namespace raven::render {

// One run of a comparison: its label ("mrac/adaptive"), its folder (holds
// timeseries.csv) and its summary's events.
struct CompareRun {
  std::string label, dir;
  std::vector<PlotEvent> events;
  std::string tracked;  // the vehicle whose error is drawn (the failed one), "" = the first
};

// One figure of the table (compare.csv): its name, unit and value per run
// label (NaN where absent or faulted).
struct CompareFigure {
  std::string name, unit;
  std::map<std::string, double> value;
};

struct CompareFigureOptions {
  std::string title;  // the scenario, e.g. "default"
  std::vector<CompareRun> runs;
  std::vector<CompareFigure> figures;  // the bars, in this order
  std::vector<PlotCircle> obstacles;   // drawn on the trajectories
  Eigen::Vector2d room_m = Eigen::Vector2d::Zero();
  std::string out_dir;
  std::string gnuplot = "gnuplot";
};

// Writes compare_trajectories.png (formation worlds: one panel per run),
// compare_time.png and compare_figures.png into out_dir (and the .gp scripts);
// returns the figures written. Throws std::runtime_error.
std::vector<std::string> PlotCompare(const CompareFigureOptions& o);

// One mission of a sweep: its phase, figures and collision class ("" = none;
// else the first of pillar, trailing, leading, opposite, other, wall, or
// "failed vehicle down").
struct SweepCurvePoint {
  double theta_rad = 0, d_min_m = NAN, departure_m = NAN;
  std::string cls;
  bool ok = true;  // flown to its end (else drawn as failed, no figures)
};
struct SweepCurve {
  std::string label;  // "bi-bo"
  std::vector<SweepCurvePoint> points;
};
struct SweepCurvePanel {
  std::string title;  // "75% loss (lambda = 0.25 left)"
  std::vector<SweepCurve> curves;
};

// Writes `png` (and its .gp script): three rows (d_min, departure radius,
// collision class against theta_fail), a column per panel. Returns the files.
std::vector<std::string> PlotSweepCurves(const std::vector<SweepCurvePanel>& panels, const std::string& title,
                                         const std::string& png, const std::string& gnuplot = "gnuplot");

}  // namespace raven::render
