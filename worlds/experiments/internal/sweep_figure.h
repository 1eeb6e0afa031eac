// regions.png of a sweep. Internal: included by worlds/experiments/sweep_*.cpp
// only.
#pragma once

#include <string>
#include <vector>

#include "worlds/experiments/sweep_rows.h"

namespace raven::worlds::internal {

// Fig. 6-5/6-6 style: one polar panel per severity (and --set value), one
// ring per combination, a mark at each theta_fail whose mission collided,
// coloured by class. Returns the figures written; throws when gnuplot is
// missing or fails.
std::vector<std::string> PlotRegionsFigure(const SweepDefinition& d, const std::vector<SweepRow>& rows,
                                           const std::string& png);

// Against theta_fail, a column per severity (and --set value), a curve per
// combination: d_min, the departure radius and each mission's collision
// class. Throws when the sweep has no theta_fail axis or gnuplot fails.
std::vector<std::string> PlotSweepCurvesFigure(const SweepDefinition& d, const std::vector<SweepRow>& rows,
                                               const std::string& title, const std::string& png);

}  // namespace raven::worlds::internal
