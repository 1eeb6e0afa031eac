// Per-run figures from a run's timeseries.csv, drawn by gnuplot (pngcairo and
// svg terminals) from generated scripts. Generic on column names: a figure
// appears when its columns exist, so later features just add columns.
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace raven::render {

struct PlotCircle {
  Eigen::Vector2d centre_m = Eigen::Vector2d::Zero();  // [m]
  double radius_m = 0.15;                              // [m]
  std::string label;
};

// A moment of the run (summary.json's events): kind "failure", "crash",
// "down", "collision", ...; marked on every plot against time.
struct PlotEvent {
  double t_s = 0.0;
  std::string vehicle, kind, detail;
};

struct PlotOptions {
  std::string run_dir;             // holds timeseries.csv (and summary.json)
  std::string out_dir;             // default: run_dir/plots
  bool svg = true;                 // also write .svg next to each .png
  int width = 1200, height = 900;  // PNG size [px]
  // Drawn on the birds-eye trajectory when known (from the scenario).
  std::vector<PlotCircle> obstacles;
  Eigen::Vector2d room_m = Eigen::Vector2d::Zero();  // x, y extent; zero = unknown
  // Put in every figure's title: which run this is (scenario, inner/outer
  // loops, seed), e.g. "default: inner mrac, outer adaptive, seed 1".
  std::string run_label;
  // Marked on the time plots (and where the vehicle was, on the trajectory).
  // Empty: failures, crashes and down are read off the time series' lambda,
  // crashed and down columns (collisions need the summary).
  std::vector<PlotEvent> events;
  // The health monitor's thresholds (summary.json "health"), drawn on the
  // lambda figure; NaN when the run had no monitor.
  double health_degraded_below = NAN, health_healthy_above = NAN;
  std::string gnuplot = "gnuplot";  // executable
};

struct PlotResult {
  std::vector<std::string> files;    // written figures
  std::vector<std::string> skipped;  // "figure: why" for figures without data
};

// A file read back that is not what raven wrote (missing, cut short, a
// word for a number, time going back): bad input, not a failure to plot.
struct BadInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A CSV table: header names and numeric columns.
struct Table {
  std::vector<std::string> names;
  std::vector<std::vector<double>> columns;
  int index(const std::string& name) const;  // -1 if absent
  size_t rows() const { return columns.empty() ? 0 : columns[0].size(); }
};
// Reads a CSV with one header line: every row has the header's fields, no
// line is longer than 1 MiB. With `numbers_only` (a time series) every
// field is a number (nan and inf included: a figure not measured yet); else
// a field that is not one reads as 0 (an F-16 table's law names). Throws
// BadInput naming the file and line.
Table ReadCsv(const std::string& path, bool numbers_only = false);

// Amplitude spectrum of a uniformly sampled signal (mean removed, Hann
// window, zero-padded to a power of two; Eigen's FFT): frequencies [Hz] and
// one-sided amplitudes in the signal's unit.
void AmplitudeSpectrum(const std::vector<double>& x, double sample_hz, std::vector<double>& f_hz,
                       std::vector<double>& amp);

// Writes the figures; throws BadInput if the CSV is missing or not a time
// series, std::runtime_error if gnuplot or a write fails.
PlotResult PlotRun(const PlotOptions& opts);

}  // namespace raven::render
