// The collision-region figure of a theta_fail sweep (thesis figs. 6-5, 6-6):
// one polar panel per severity, one ring per inner/outer combination, a mark
// at every failure phase whose mission collided, coloured by class. Drawn by
// gnuplot (pngcairo) from a generated script kept next to the figure.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace raven::render {

struct RegionRing {
  std::string label;                                  // e.g. "bi-bo"
  std::vector<std::pair<double, std::string>> marks;  // (theta_fail [rad], class)
  int missions = 0;                                   // flown to their end (status ok); 0: no share printed
  int collided = 0;             // of those, with a collision of any class (a vehicle down alone is not one)
  std::vector<double> sampled;  // every theta_fail [rad] flown to its end: a small grey dot on the ring
};

struct RegionPanel {
  std::string title;  // e.g. "75% loss"
  std::vector<RegionRing> rings;
};

// Writes `png` (and the .gp script beside it); returns the files written.
// Throws std::runtime_error if gnuplot is missing or fails.
std::vector<std::string> PlotRegions(const std::vector<RegionPanel>& panels, const std::string& png,
                                     const std::string& gnuplot = "gnuplot");

}  // namespace raven::render
