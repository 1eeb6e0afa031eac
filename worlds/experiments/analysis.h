// The certification commands (thesis 4.1, 4.2.4, 3.23):
//   raven margin PLANT_OR_WORLD --controller LAW   critical delay tau_crit (and tau* for TDR)
//   raven margin f16 --candidates                  the 8 TDR candidates of figs. 4-13/4-14
//   raven df --am -4 --gamma 20 --sigma 1          describing function, margins, fig. 4-5
//   raven gains PLANT_OR_WORLD                     the (3.23) gains with each ingredient
// See controllers/README.md and worlds/f16/MARGINS.md. The options are
// registered in worlds/cli/analysis_command.cpp.
#pragma once

#include <cmath>
#include <string>
#include <vector>

namespace raven::worlds {

struct MarginArgs {
  std::string target, controller, out, tuned;
  double design_delay = -1, tolerance = 0.002, max_delay = 2.0;
  double omega_bound = NAN, omega_f_bound = NAN, omega_margin = 1.25;  // NaN: not stated
  bool candidates = false;
  int budget = 120;
  double tau_goal = 0.03;
  std::string designs = "5,10,20,30,40,60,80,100";
  std::vector<std::string> sets;
  double duration = -1, bound = 1.0, window = -1, floor = 0.02;
};

struct DfArgs {
  double a_m = -4, gamma = 20, sigma = 1;
  std::string gammas = "1,2,5,10,20,50,100,200,500";
  std::string out = "out/df";
  bool no_sim = false;
};

struct GainsArgs {
  std::string target;
  double lambda_bar = NAN, r_max = NAN, gamma0 = 1e-3;  // NaN: the plant's or world's own
  std::vector<std::string> sets;
};

// On failure each prints one line `raven: error: --field: what` and throws
// CommandFailed (worlds/experiments/command_error.h) with the exit code.
void RunMarginCommand(const MarginArgs& a);
void RunDfCommand(const DfArgs& a);
void RunGainsCommand(const GainsArgs& a);

}  // namespace raven::worlds
