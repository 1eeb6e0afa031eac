// The certification commands (thesis 4.1, 4.2.4, 3.23):
//   raven margin PLANT_OR_WORLD --controller LAW   critical delay tau_crit (and tau* for TDR)
//   raven margin f16 --candidates                  the 8 TDR candidates of figs. 4-13/4-14
//   raven df --am -4 --gamma 20 --sigma 1          describing function, margins, fig. 4-5
//   raven gains PLANT_OR_WORLD                     the (3.23) gains with each ingredient
// See controllers/README.md and worlds/f16/MARGINS.md.
#pragma once

namespace CLI {
class App;
}

namespace raven::worlds {
// Registers margin, df and gains on `app`. On failure a callback prints one
// line `raven: error: --field: what` and throws CLI::RuntimeError(2).
void add_analysis_commands(CLI::App& app);
}  // namespace raven::worlds
