// Figures of the F-16 benchmark (thesis figs. 4-6 to 4-10) from the CSV files
// `raven f16 --series` writes: angle-of-attack tracking and elevator
// deflection per controller, and the normalised cost J per controller.
#pragma once

#include <string>
#include <vector>

namespace raven::render {

// Writes, for every table_tauNNN.csv in `dir` with its series_<law>_tauNNN.csv
// files: alpha_tauNNN, elevator_tauNNN and cost_tauNNN (.png, and .svg if
// asked) into out_dir. Returns the files written; throws std::runtime_error
// if there is nothing to plot or gnuplot fails.
std::vector<std::string> PlotF16(const std::string& dir, const std::string& out_dir, bool svg,
                                 const std::string& gnuplot = "gnuplot");

}  // namespace raven::render
