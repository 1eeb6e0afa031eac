// `raven margin`, `raven df`, `raven gains`: options of the certification
// commands (worlds/experiments/analysis.h).
#include "worlds/cli/commands.h"

#include <memory>

#include <CLI/CLI.hpp>

#include "worlds/cli/internal/common.h"
#include "worlds/experiments/analysis.h"

namespace raven::worlds {
namespace {

// Bounds of the numbers these commands take, each checked as it is parsed
// (cli::Number): a delay past 10 s is no loop delay (the F-16 benchmark
// flies at most 1.5 s, a scenario's delay is a few controller steps), and a
// stated omega bound past the watchdog's bound on adaptive-law state (1e9)
// is no bound.
constexpr double kMaxDelay = 10.0;
constexpr double kMaxAdaptive = 1e9;

}  // namespace

void AddAnalysisCommands(CLI::App& app) {
  auto ma = std::make_shared<MarginArgs>();
  CLI::App* m =
      app.add_subcommand("margin", "Critical loop delay tau_crit of a controller (thesis 4.2.4), tau* (4.74)");
  m->add_option("target", ma->target, "Built-in plant (f16) or a world file")->required();
  m->add_option("--controller", ma->controller, "Law: baseline, mrac, apc, cmrac, bgf, capc, tdr (f16 also lqrstar)");
  m->add_option("--out", ma->out, "Output folder (default out/margin_...)");
  m->add_option("--tuned", ma->tuned, "F-16 tuned-parameter JSON (default worlds/f16/tuned/tauNNN.json)");
  m->add_option("--design-delay", ma->design_delay,
                "Delay the controller is designed for [s] (f16 default 0.08; world: its delay)")
      ->check(cli::Number(0, kMaxDelay, "s"));
  m->add_option("--tolerance", ma->tolerance, "Bisection bracket width [s]")
      ->check(cli::Number(0, 1, "s", true))
      ->capture_default_str();
  m->add_option("--max-delay", ma->max_delay, "Largest true delay tried [s]")
      ->check(cli::Number(0, kMaxDelay, "s", true))
      ->capture_default_str();
  m->add_option("--omega-bound", ma->omega_bound, "Stated bound on ||omega|| (default: measured x --omega-margin)")
      ->check(cli::Number(0, kMaxAdaptive, ""));
  m->add_option("--omega-f-bound", ma->omega_f_bound,
                "Stated bound on ||omega_f|| (default: measured x --omega-margin)")
      ->check(cli::Number(0, kMaxAdaptive, ""));
  m->add_option("--omega-margin", ma->omega_margin, "Factor on the measured omega bounds")
      ->check(cli::Number(1, 1000, ""))
      ->capture_default_str();
  m->add_flag("--candidates", ma->candidates, "F-16: the 8 TDR candidates of 4.2.4 (figs. 4-13, 4-14)");
  m->add_option("--designs", ma->designs, "tau_design values of the candidates [ms]")
      ->check(cli::NumberList(0, 1000 * kMaxDelay, "ms", true))
      ->capture_default_str();
  m->add_option("--budget", ma->budget, "Runs per candidate design (0: the tuned TDR, only scaled)")
      ->check(cli::WholeNumber(0, 100000))
      ->capture_default_str();
  m->add_option("--tau-goal", ma->tau_goal, "tau_goal of J2 (4.81) [s]")
      ->check(cli::Number(0, kMaxDelay, "s", true))
      ->capture_default_str();
  m->add_option("--set", ma->sets, "World: override a scenario key (repeatable)");
  m->add_option("--duration", ma->duration, "World: run length [s] (default: the scenario's)")
      ->check(cli::Number(0, 3600, "s", true));
  m->add_option("--bound", ma->bound, "World: position-error bound [m]")
      ->check(cli::Number(0, 1000, "m", true))
      ->capture_default_str();
  m->add_option("--window", ma->window, "World: envelope window [s] (default: duration / 4)")
      ->check(cli::Number(0, 3600, "s", true));
  m->add_option("--floor", ma->floor, "World: envelopes below this count as decayed [m]")
      ->check(cli::Number(0, 1000, "m"))
      ->capture_default_str();
  m->callback([ma] { RunMarginCommand(*ma); });

  auto da = std::make_shared<DfArgs>();
  CLI::App* d = app.add_subcommand("df", "Describing function of the pi-function MRAC loop (thesis 4.1, fig. 4-5)");
  d->add_option("--am", da->a_m, "Reference model pole a_m < 0")
      ->check(cli::Number(-1e6, 0, "", false, true))
      ->capture_default_str();
  d->add_option("--gamma", da->gamma, "Adaptation rate gamma > 0")
      ->check(cli::Number(0, 1e6, "", true))
      ->capture_default_str();
  d->add_option("--sigma", da->sigma, "pi-function width sigma > 0")
      ->check(cli::Number(0, 1e6, "", true))
      ->capture_default_str();
  d->add_option("--gammas", da->gammas, "gamma values of the margin sweep")
      ->check(cli::NumberList(0, 1e6, "", true))
      ->capture_default_str();
  d->add_option("--out", da->out, "Output folder")->capture_default_str();
  d->add_flag("--no-sim", da->no_sim, "Skip the simulated critical delays");
  d->callback([da] { RunDfCommand(*da); });

  auto ga = std::make_shared<GainsArgs>();
  CLI::App* g = app.add_subcommand("gains", "The (3.23) adaptive gains with each ingredient");
  g->add_option("target", ga->target, "Built-in plant (f16) or a world file")->required();
  g->add_option("--lambda-bar", ga->lambda_bar,
                "Worst-case effectiveness Lambda_bar (default: f16 0.5, world its lambda_bar)")
      ->check(cli::Number(0, 1, "", true));
  g->add_option("--r-max", ga->r_max, "Largest reference amplitude (default: f16 0.1 rad, world its r_max)")
      ->check(cli::Number(0, 1000, "", true));
  g->add_option("--gamma0", ga->gamma0, "Gamma_0")->check(cli::Number(0, 1e6, ""))->capture_default_str();
  g->add_option("--set", ga->sets, "Override a scenario key (repeatable)");
  g->callback([ga] { RunGainsCommand(*ga); });
}

}  // namespace raven::worlds
