// The F-16 short-period time-delay benchmark of thesis section 4.2.3:
// plant (4.75)-(4.76), uncertainty (4.77), integrated alpha error (4.78),
// cost (4.79) normalised by LQR* (4.80), NLopt tuning of each law's free
// parameters, tables 4.2/4.3 and the 40 ms motivational case (figs. 4-6..4-8).
#pragma once

#include <map>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "controllers/adaptive.h"
#include "controllers/linalg.h"
#include "controllers/plant.h"

namespace raven::f16 {

// The alpha command (rad) at time t (s): steps, a ramp and a sinusoid, bounded by 0.1 rad.
//   [0,1) 0 | [1,10) 0.1 | [10,15) ramp 0.1 -> -0.1 | [15,22) -0.1 |
//   [22,30) 0.05 + 0.05 sin(2 pi 0.2 (t-22)) | [30,inf) 0.
double AlphaCommand(double t);

// What LQR*'s tracking error e_LQR* of (4.80) is measured against.
enum class LqrError {
  Reference,  // the nominal reference model (4.33) the adaptive laws follow (x_m of A_m = A + B K_x)
  Own,        // LQR*'s own closed loop A + B K* with r(t - tau): only the delay's effect remains
};
const char* LqrErrorName(LqrError e);

// The longest input delay the benchmark is flown at [s]: the top of
// CriticalDelay's search, past the fixed gains' critical delays (120 ms
// baseline, 700 ms LQR*; worlds/f16/RESULTS.md); the thesis's tables are at
// 0.08 and 0.25 s.
inline constexpr double kMaxDelayS = 1.5;

struct BenchmarkOptions {
  double dT = 0.01;        // s, controller (and simulation) step; every delay must be a multiple
  double duration = 40.0;  // s, simulated time per run
  double delay = 0.08;     // s, input delay tau
  double diverge = 10.0;   // rad (or rad/s), |state| beyond which a run is declared diverged
  // Readings of the thesis that change tables 4.2-4.3 (worlds/f16/RESULTS.md):
  // (4.50)'s ||Gamma^T Gamma||, the regressor delay of MRAC/CMRAC/BGF (4.35), and e_LQR* (4.80).
  control::ForgettingNorm forgetting_norm = control::ForgettingNorm::Spectral;
  bool delayed_regressor = true;  // MRAC, CMRAC, BGF adapt with u(t - tau), phi(t - tau) as (4.35)
  LqrError lqr_error = LqrError::Own;
  void validate() const;  // throws std::invalid_argument naming the field
};

// The constant benchmark model: nominal and true plants, the LQR and LQR* designs.
struct Benchmark {
  control::DelayedPlant nominal;  // (4.76) + (4.78), Lambda = 1
  control::PlantTruth truth;      // (4.77): Lambda = 0.5, K_pert = [-4.6839 -9.8197 0]
  control::LqrResult lqr;         // Q = diag(0,0,100), R = 1 on the nominal plant
  control::LqrResult lqr_star;    // same weights on the true plant (LQR*)
  Eigen::MatrixXd Q_lqr, R_lqr;
};
Benchmark MakeBenchmark(double delay);

// Time series of one run (filled only when requested).
struct Series {
  std::vector<double> t, alpha, alpha_cmd, alpha_m, q, delta_e, Lambda_hat;
};

struct RunSummary {
  std::string law;
  bool diverged = false;
  double e_norm = 0;      // ||alpha - alpha_m||_2 over the run, alpha_m of the reference model (4.33) (rad s^1/2)
  double e_cmd_norm = 0;  // ||alpha - alpha_cmd||_2, the raw command-following error (rad s^1/2)
  double u_norm = 0;      // ||delta_e||_2 (deg s^1/2)
  double du_norm = 0;     // ||d delta_e / dt||_2 (deg s^-1/2)
  double max_abs_u = 0;   // deg
  long floor_hits = 0;    // Lambda_floor guard activations
  Series series;
};

// Simulates one law (config) with baseline gain K_x on the true delayed plant.
RunSummary RunLaw(const Benchmark& bench, const BenchmarkOptions& opt, const control::AdaptiveConfig& config,
                  const Eigen::MatrixXd& K_x, bool record = false);

// LQR*: the baseline designed with perfect knowledge of the uncertainty.
RunSummary RunLqrStar(const Benchmark& bench, const BenchmarkOptions& opt, bool record = false);

// Normalised figures (4.80) and cost (4.79) against LQR*.
struct Normalised {
  double e = 0, u = 0, du = 0, J = 0;
};
Normalised Normalise(const RunSummary& run, const RunSummary& lqr_star);

// Range of the LQR K_x over all 2^6 corner roundings (+-5e-5) of the
// four-digit A_p, B_p printed in (4.76): explains the gap to the thesis K_x.
std::pair<Eigen::RowVectorXd, Eigen::RowVectorXd> LqrRoundingRange();

// Smallest delay on a grid of `step` s (up to `max_delay`) at which the fixed
// gain `K_x` (lqr_star: on the true plant as designed) leaves the alpha command
// unbounded: |alpha| > 0.5 rad within `duration` s. Returns < 0 if none.
double CriticalDelay(bool lqr_star, double step = 0.01, double max_delay = kMaxDelayS, double duration = 120.0);

// Free parameters of a table 4.1 law, in the order the tuner sees them.
std::vector<std::string> FreeParameters(control::Law law);
// Builds the config of `law` from named parameter values (missing ones: defaults);
// gamma_0 = ||Gamma(0)|| (1 + gamma_0_margin), in opt.forgetting_norm, is resolved against the regressor at opt.delay.
control::AdaptiveConfig MakeConfig(control::Law law, const std::map<std::string, double>& params,
                                   const Benchmark& bench, const BenchmarkOptions& opt);
// Default start point of the tuner for each parameter (also used when no tuned file exists).
std::map<std::string, double> DefaultParameters(control::Law law);

struct TuneOptions {
  int budget = 1500;    // objective evaluations per law (fixed, shared by the restarts)
  bool verbose = true;  // print progress every 10 evaluations
};
struct TuneResult {
  std::map<std::string, double> params;
  double J = 0;
  int evaluations = 0;
  double seconds = 0;
};
// Minimises J (4.79) of `law` at opt.delay with NLopt LN_BOBYQA on log10 of
// each parameter within documented bounds (see ParameterBounds()).
TuneResult Tune(control::Law law, const Benchmark& bench, const BenchmarkOptions& opt, const RunSummary& lqr_star,
                const TuneOptions& topt);
// log10 bounds of each parameter.
std::pair<double, double> ParameterBounds(const std::string& name);

// Tuned-parameter files: {"delay": s, "dT": s, "duration": s, "budget": n,
// "readings": {"forgetting_norm": "spectral", "delayed_regressor": true, "lqr_error": "own"},
// "laws": {"MRAC": {"gamma_theta": ..., ...}, ...}}.
using TunedSet = std::map<std::string, std::map<std::string, double>>;
// The file's text. The library writes no files itself (it links the control
// library alone); callers write it with engine::WriteTextAtomic.
std::string TunedJson(const TunedSet& set, const BenchmarkOptions& opt, int budget);
TunedSet ReadTuned(const std::string& path);
// Empty if the file was tuned with opt's delay, dT, duration and readings; else a description of the mismatch.
std::string TunedMismatch(const std::string& path, const BenchmarkOptions& opt);

}  // namespace raven::f16
