// Delay margins on the F-16 benchmark (thesis 4.2.4): runs with the true
// loop delay changed and the controller left as designed, the critical delay
// tau_crit by bisection, the regressor bounds ||omega||, ||omega_f|| measured
// along a run, the theory margin tau* of (4.74), and the 8 TDR candidates of
// figs. 4-13/4-14 designed for tau_design with J (4.79) minimised under
// tau* >= tau_design.
#pragma once

#include <limits>
#include <map>
#include <string>
#include <vector>

#include "controllers/analysis.h"
#include "worlds/experiments/f16/f16.h"

namespace raven::f16 {

struct MarginOptions {
  double dT = 0.01;            // s, controller and simulation step
  double design_delay = 0.08;  // s, the delay the controller is built for (a multiple of dT)
  double duration = 60.0;      // s: the 40 s command of AlphaCommand(), then 20 s of zero command
  // Unstable (controllers/analysis.h) on s = |alpha - alpha_m|: beyond 0.5 rad,
  // or the envelope over [50, 60] s at least 0.995 x that over [40, 50] s (and
  // above 1e-6 rad). The rule against the first window is off: the command
  // excites the loop after t = 1 s, and the baseline on the true plant is
  // stable with a 58 s decay time (poles -0.017 +- 0.68i), which that rule
  // would call unstable.
  control::InstabilityCriterion criterion{0.5, 10.0, 0.995, std::numeric_limits<double>::infinity(), 1e-6};
  double tolerance = 0.002;  // s, bisection bracket width
  double max_delay = 2.0;    // s, give up above this
  void validate() const;     // throws std::invalid_argument naming the field
};

struct MarginRun {
  RunSummary summary;                 // e_norm, u_norm, ... over the first 40 s (as tables 4.2/4.3)
  control::StabilityVerdict verdict;  // over the whole run
  double omega_max = 0;               // max ||[u(t - lag); phi(t - lag)]||, the regressor of Gamma (4.49)
  double omega_f_max = 0;             // max ||[u_f; phi_f]|| (4.40) (0 without the indirect part)
};

// One run: the controller `config` (with baseline K_x) compiled for
// opt.design_delay; the true plant (4.77) with input delay `true_delay`
// (any value >= 0, exact ZOH with a fractional delay); the integrator (4.78)
// keeps r(t - design_delay). lqr_star: the LQR* design on the true plant.
MarginRun RunTrueDelay(const Benchmark& bench, const control::AdaptiveConfig& config, const Eigen::MatrixXd& K_x,
                       double true_delay, const MarginOptions& opt, bool lqr_star = false);

// tau_crit of `config` by bisection: upwards from the design delay (doubled
// until unstable, then bisection to opt.tolerance); if the loop is unstable at
// the design delay, bisection between 0 (must be stable) and it.
control::CriticalDelay CriticalDelayOf(const Benchmark& bench, const control::AdaptiveConfig& config,
                                       const Eigen::MatrixXd& K_x, const MarginOptions& opt, bool lqr_star = false);

// The compiled model of `config` at the design delay (for P, B, Gamma(0)).
control::AdaptiveModel CompileAt(const Benchmark& bench, const control::AdaptiveConfig& config, double delay,
                                 double dT);

// A TDR candidate for tau_design: parameters (FreeParameters(TDR)) are
// shrunk so that tau* (4.74) >= tau_design for the stated bounds.
struct Candidate {
  double tau_design = 0;  // s
  std::map<std::string, double> params;
  control::AdaptiveConfig config;
  control::TheoryMargin theory;  // with the stated bounds
  double J = 0;                  // (4.79) at the design delay
  Normalised normalised;
  MarginRun nominal;            // the run at the design delay
  bool bounds_held = false;     // nominal.omega_max <= omega_bound and omega_f_max <= omega_f_bound
  control::CriticalDelay crit;  // simulated tau_crit
  int evaluations = 0;
};

// Enforces tau* >= tau_design: scales Gamma(0) (gamma_theta, gamma_Lambda,
// gamma_past, gamma_past_r) and gamma_0 by one factor s <= 1.
control::AdaptiveConfig ConstrainToMargin(control::AdaptiveConfig c, const control::AdaptiveModel& model,
                                          double tau_design, double omega_bound, double omega_f_bound);

// Minimises J (4.79) at the design delay under the constraint (NLopt
// LN_BOBYQA on log10 parameters, `budget` runs, start at `start`), then
// measures the nominal run and tau_crit. budget 0: no tuning, the start
// point scaled by the constraint (a one-parameter family in gamma_0).
Candidate DesignCandidate(const Benchmark& bench, const RunSummary& lqr_star, double tau_design,
                          const std::map<std::string, double>& start, double omega_bound, double omega_f_bound,
                          const MarginOptions& opt, int budget);

}  // namespace raven::f16
