// Certification tools for the adaptive laws (thesis 4.1, 4.2.2, 4.2.4, 3.23):
//   - a documented instability criterion for a sampled run and a bisection
//     for the critical delay tau_crit over any "is unstable at delay tau"
//     predicate (4.2.4: true delay increased, controller left unchanged);
//   - an exact ZOH simulator for an LTI plant with an arbitrary (fractional)
//     input delay, and the closed-form margin of the first-order delayed loop;
//   - the theory-based margin tau* of the TDR law from conditions (i), (ii)
//     under (4.74), and the largest gamma_0 that meets a design margin;
//   - the describing function N(A) of the single pi-function loop (4.15), its
//     numerical check by simulating the nonlinearity (figs. 4-3, 4-4), the
//     approximate loop N(A) G(s) with G(s) = 1/(s(s - a_m)) (4.16): limit
//     cycles, gain and phase margins; and the scalar pi-function system
//     (4.1)-(4.5) simulated directly with a loop delay;
//   - the empirical gain formula (3.23)-(3.24) with each ingredient.
// Eigen only. Every function throws std::invalid_argument with a message that
// names the bad argument.
#pragma once

#include <complex>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "controllers/adaptive.h"

namespace raven::control {

// ---------------------------------------------------------------- instability
// A run is judged from a sampled, non-negative "size" trace s_k = |signal(t_k)|
// (tracking error, state, ...) at a fixed step over a run of length T, with
// three envelopes (maxima of s over windows):
//   first = over [0, w/4), early = over [T - 2w, T - w), late = over [T - w, T].
//   unstable  if some s_k is not finite or exceeds `bound` (divergence), or
//             if late > `floor` and either
//               late >= `growth` x early  (the oscillation does not decay:
//                                          growing envelope or a limit cycle), or
//               late >= `persist` x first (at the end still as large as the
//                                          initial transient: catches bounded
//                                          irregular motion whose envelope
//                                          wanders);
//   stable    otherwise.
// The same criterion is used for every controller and plant; only the bound,
// window and floor carry the plant's units and time scale.
struct InstabilityCriterion {
  double bound = 1.0;     // divergence bound on s (> 0), in the signal's units
  double window_s = 5.0;  // envelope window w in s (> 0); the run must last >= 2w
  double growth = 0.98;   // late/early ratio that counts as not decaying (> 0)
  double persist = 1.0;   // late/first ratio that counts as not decaying (> 0; +inf: rule off)
  double floor = 1e-9;    // envelopes at or below this count as decayed (>= 0)
  void validate() const;
};

struct StabilityVerdict {
  bool unstable = false;
  std::string reason;                     // "diverged (...)", "envelope not decaying (...)", or "decaying (...)"
  double peak = 0;                        // max s over the run (inf if not finite)
  double first = 0, early = 0, late = 0;  // the three envelopes
};

// dt: sample step of the trace (> 0). The trace may end early (a diverged run
// stopped by the caller): then it must contain a sample beyond `bound` or a
// non-finite one, else the envelopes are taken over what there is.
StabilityVerdict ClassifyTrace(const std::vector<double>& trace, double dt, const InstabilityCriterion& c);

// ---------------------------------------------------------------- bisection
struct BisectionOptions {
  double lo = 0.0;          // s, a delay expected to be stable (>= 0)
  double hi = 0.1;          // s, first guess of an unstable delay (> lo)
  double tolerance = 1e-3;  // s, final bracket width (> 0)
  double max_delay = 10.0;  // s, hi is doubled up to this while the loop stays stable
  double quantum = 0.0;     // s, if > 0 every delay tried is a whole multiple of it
  void validate() const;
};

struct DelayProbe {
  double tau = 0;
  bool unstable = false;
};

struct CriticalDelay {
  bool found = false;     // a valid bracket [lo, hi] was established and refined
  double lo = 0, hi = 0;  // lo was judged stable, hi unstable, hi - lo <= tolerance (or one quantum)
  double tau_crit = std::numeric_limits<double>::quiet_NaN();  // (lo + hi) / 2 when found
  std::string note;                // why not found: unstable at lo, or stable up to max_delay
  std::vector<DelayProbe> probes;  // every evaluation, in order
};

// tau_crit of `unstable(tau)`, assuming one stable->unstable transition
// (then tau_crit is the smallest unstable delay to within the tolerance):
// checks lo (must be stable), grows hi by doubling until unstable, then
// bisects. With a quantum, delays are rounded to its multiples and the
// bracket is refined down to one quantum.
CriticalDelay FindCriticalDelay(const std::function<bool(double)>& unstable, const BisectionOptions& options);

// ---------------------------------------------------------------- delayed LTI plant
// xdot = A x + B w(t - tau), w held constant over each step [k dT, (k+1) dT),
// w = 0 before t = 0; tau >= 0 need not be a multiple of dT. Exact:
// with tau = (p + f) dT, 0 <= f < 1,
//   x_{k+1} = e^{A dT} x_k + e^{A (1-f) dT} G(f dT) w_{k-p-1} + G((1-f) dT) w_{k-p},
//   G(h) = int_0^h e^{A s} ds B.
class FractionalDelayLti {
 public:
  FractionalDelayLti(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double dT, double tau);
  void reset(const Eigen::VectorXd& x0);
  void step(const Eigen::Ref<const Eigen::VectorXd>& w);  // issue w_k, advance to t_{k+1}
  const Eigen::VectorXd& x() const { return x_; }
  double tau() const { return tau_; }

 private:
  Eigen::MatrixXd Phi_, G_early_, G_late_, hist_;
  Eigen::VectorXd x_;
  Eigen::Index p_ = 0;
  long k_ = 0;
  double tau_ = 0;
};

// Delay margin of xdot = a x - k x(t - tau): the loop is stable at tau = 0 iff
// k > a; for k <= |a| (a < 0) it is stable for every delay (returns +inf);
// otherwise tau* = acos(a / k) / sqrt(k^2 - a^2) (pi / (2k) when a = 0).
double FirstOrderDelayMargin(double a, double k);

// Delay margin of the continuous LTI loop x' = A x + B u(t - tau), u = K x
// (one input): the smallest PM / w over the gain crossovers |L(j w)| = 1 of
// L(s) = -K (sI - A)^-1 B, searched on a log grid of w in [w_min, w_max]
// (refined by bisection). +inf if |L| never crosses 1. A + B K must be Hurwitz.
double LtiDelayMargin(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& K, double w_min = 1e-4,
                      double w_max = 1e4);

// ---------------------------------------------------------------- theory margin (4.74)
// Conditions under (4.74) for the TDR law with ||Gamma(t)|| <= gamma_0:
//   (i)  Q - 2 tau (gamma_0^2 + 1) ||omega||^2 P B B^T P > 0
//        <=> tau < tau_i = 1 / (2 (gamma_0^2 + 1) omega_bar^2 mu),
//            mu = lambda_max(L^-1 P B B^T P L^-T), Q = L L^T;
//   (ii) gamma_c - tau gamma_0^2 gamma_c^2 ||omega_f||^2 > 0
//        <=> tau < tau_ii = 1 / (gamma_0^2 gamma_c omega_f_bar^2);
// tau* = min(tau_i, tau_ii) (+inf when a bound makes a condition void).
struct TheoryMarginInput {
  Eigen::MatrixXd Q;         // n x n SPD of (4.58)
  Eigen::MatrixXd P;         // n x n, A_m^T P + P A_m = -Q
  Eigen::MatrixXd B;         // n x m
  double gamma_0 = 0;        // bound on ||Gamma(t)|| (>= 0), (4.50)
  double gamma_c = 0;        // indirect weight (>= 0); 0 drops condition (ii)
  double omega_bound = 0;    // bound on ||omega(t - tau)|| (>= 0)
  double omega_f_bound = 0;  // bound on ||omega_f(t - tau)|| (>= 0)
};
struct TheoryMargin {
  double mu = 0;        // lambda_max(L^-1 P B B^T P L^-T)
  double tau_i = 0;     // s, condition (i)
  double tau_ii = 0;    // s, condition (ii)
  double tau_star = 0;  // s, min of the two
  int binding = 0;      // 1 or 2: which condition sets tau*
};
TheoryMargin ComputeTheoryMargin(const TheoryMarginInput& in);
// The input for a compiled law: Q, P, B from the model, gamma_0, gamma_c from the config.
TheoryMarginInput TheoryInput(const AdaptiveConfig& config, const AdaptiveModel& model, double omega_bound,
                              double omega_f_bound);
// Largest gamma_0 with tau* >= tau_design for the other inputs as given
// (in.gamma_0 ignored); throws std::invalid_argument if even gamma_0 = 0
// cannot reach tau_design (condition (i) with the stated omega bound).
double Gamma0ForMargin(const TheoryMarginInput& in, double tau_design);

// J2 of (4.81): (e^2 + u^2 + du^2)/3 + 1/(tau_bar)^2, tau_bar = tau / tau_goal.
double CostJ2(double e_bar, double u_bar, double du_bar, double tau, double tau_goal);

// ---------------------------------------------------------------- describing function (4.1)
// pi(z) of (4.2): 1 for |z| <= 0.5, else 0.
double PiFunction(double z);
// N(A) of (4.15): (2 gamma / pi) [asin(s/A) - (s/A) sqrt(1 - (s/A)^2)], s = sigma/2.
// Requires sigma > 0, gamma >= 0 and A > sigma/2 (below, the loop is linear with gain gamma).
double DescribingFunction(double A, double sigma, double gamma);

// The nonlinearity of figs. 4-3/4-4 simulated for the input A sin(omega t)
// (x = -A sin(omega t)): w1 = pi(x/sigma) A sin, w2 = gamma int w1 dt,
// w3 = pi(x/sigma) w2, w4 = d w3/dt, integrated with `steps_per_period`
// midpoint steps for `periods` periods. Returns the first Fourier sine
// coefficient b1 of w4 over the last period, computed by parts as
// b1 = -(omega/pi) int_0^{2 pi} w3 cos(theta) d theta, which keeps the
// impulses of w4 at the window edges (4.13). N = b1 / A.
double SimulatedFirstHarmonic(double A, double sigma, double gamma, double omega, int steps_per_period = 20000,
                              int periods = 3);

// G(j omega) of (4.16).
std::complex<double> pi_loop_G(double a_m, double omega);

// The approximate loop N(A) G(s) for a_m < 0, gamma > 0.
struct PiLoopMargins {
  bool limit_cycle = false;  // -1/N(A) (real, <= -1/gamma) meets G(j omega) at finite omega
  double limit_cycle_amplitude = 0, limit_cycle_omega = 0;  // if so (A and omega at the meeting)
  double gain_margin = 0;                                   // factor on N before G(j omega) reaches -1/N; +inf if never
  double phase_margin_deg = 0;  // worst case over A, at N = gamma (A -> sigma/2+ or linear region)
  double crossover_rad_s = 0;   // |gamma G(j w_c)| = 1
  double delay_margin_s = 0;    // phase margin / crossover: delay the linear loop tolerates
  double phase_crossover_rad_s = std::numeric_limits<double>::infinity();  // where angle G = -180 deg
};
// The phase crossover is searched numerically on a log grid of omega in
// [1e-4, 1e4] |a_m| rad/s (refined by bisection); the gain crossover is the
// closed form w_c^2 = (sqrt(a_m^4 + 4 gamma^2) - a_m^2) / 2.
PiLoopMargins ComputePiLoopMargins(double a_m, double gamma, double sigma);

// The describing-function prediction for the loop with a delay tau on u:
// N(A) G(j w) e^{-j w tau} = -1. Since N(A) in (0, gamma] and the delay
// margin of K G(s) falls with K, a limit cycle exists iff tau exceeds the
// delay margin at K = gamma; then K is the gain whose delay margin is tau,
// w its crossover, and A solves N(A) = K (the oscillation of x).
struct DelayedLimitCycle {
  bool exists = false;
  double gain = 0, amplitude = 0, omega = 0;  // K, A, w
};
DelayedLimitCycle PiDelayedLimitCycle(double a_m, double gamma, double sigma, double tau);

// The scalar pi-function system (4.1)-(4.5) with a loop delay tau on u:
//   x' = a_m x + theta pi((x - C)/sigma) + u(t - tau),  u = -theta_hat pi((x - C)/sigma) + b_m r,
//   theta_hat' = gamma pi((x - C)/sigma) (x - x_m),      x_m' = a_m x_m + b_m r
// (the reference model (4.3) with x_m, as in (4.6)). Explicit Euler at step h;
// u(t - tau) by linear interpolation of the issued u (u = 0 before t = 0).
struct PiSystem {
  double a_m = -4, theta = 0, C = 0, sigma = 1, gamma = 20, b_m = 4;
  double x0 = 0.1, theta_hat0 = 0;  // initial state (x_m(0) = 0)
  std::function<double(double)> r;  // reference; empty: r = 0
  void validate() const;
};
struct PiRun {
  std::vector<double> t, x, x_m, theta_hat, u;
};
PiRun SimulatePiSystem(const PiSystem& sys, double tau, double duration, double h = 1e-3);

// ---------------------------------------------------------------- gains (3.23)
// Gamma = |diag(vartheta)| / (tau_min p r_max) + Gamma_0 (3.23): vartheta the
// row sums of theta_bar* of (3.24) for Lambda = Lambda_bar (the worst case):
// K_x* = -K_x^T Lambda_bar^-1 (n x m), theta_r* = I_{q x m} Lambda_bar^-1,
// theta_d* = 1_{1 x m}; tau_min the reference model's smallest time constant
// (1 / max |Re lambda(A_m)|); p = ||B^T P||_2.
struct Gains323Result {
  Eigen::MatrixXd theta_bar;  // regressor length x m
  Eigen::VectorXd vartheta;   // row sums
  double tau_min = 0, p_norm = 0, r_max = 0, gamma0 = 0;
  Eigen::VectorXd gamma;  // the diagonal of Gamma
};
// lambda_bar: m diagonal entries of Lambda_bar (> 0); r_max > 0; gamma0 >= 0;
// with_reference / with_bias: whether the regressor carries r and 1 after x.
Gains323Result Gains323(const AdaptiveModel& model, const Eigen::VectorXd& lambda_bar, double r_max, double gamma0,
                        bool with_reference, bool with_bias);

}  // namespace raven::control
