// The health monitor of a health-aware mission manager (thesis section
// 7.2: CMRAC's "online health estimates ... passed to the mission
// manager, allowing it to decide which vehicles can perform certain tasks
// or which vehicles need to come in for repairs").
//
// Per vehicle, from the inner loop's estimate of its collective control
// effectiveness lambda_hat (Lambda_hat_11 of CMRAC's (4.47), MRAC's implied
// estimate, 1 for a loop without one; vehicles::CollectiveHealthEstimate),
// sampled at the controller rate, a decision: healthy or degraded.
//
//   healthy -> degraded: lambda_hat < degraded_below, or the tracking error
//                        > track_error_above_m, at every sample for dwell_s
//                        (from the first such sample)
//   degraded -> healthy: lambda_hat > healthy_above and the tracking error
//                        < track_error_healthy_m at every sample for
//                        clear_dwell_s
//
// The tracking error (the distance of the vehicle from its command) is the
// second input: a loss the law does not read as lost collective
// effectiveness (one rotor's loss shows mostly in roll, pitch and yaw) still
// shows as a vehicle off its command. Off by default (both thresholds
// infinite).
//
// The band between the two thresholds is hysteresis: an estimate settling
// inside it keeps the last decision. The dwell keeps a transient (a gust, a
// manoeuvre the law briefly reads as lost effectiveness) from deciding. A
// non-finite estimate (a law the watchdog is about to stop) is no evidence
// either way: it restarts both dwells and keeps the decision.
//
// Why these defaults (the study in formation/README.md, "Health monitor"):
// with no failure, over the 10 built-in worlds, MRAC and CMRAC on every
// vehicle and 10 seeds each, lambda_hat never fell below 0.9974; after a
// loss it falls by what the law's tuning lets it learn, from not at all
// (the chapter-3 hover worlds' slow gains) to 0.61.
#pragma once

#include <cmath>
#include <optional>

namespace raven::formation {

struct HealthConfig {
  double degraded_below = 0.95;             // lambda_hat under which a vehicle is degraded [-]
  double healthy_above = 0.97;              // lambda_hat over which it is healthy again [-]
  double dwell_s = 0.5;                     // how long below before the decision [s]
  double clear_dwell_s = 2.0;               // how long above before it is cleared [s]
  double track_error_above_m = INFINITY;    // tracking error over which a vehicle is degraded [m]
  double track_error_healthy_m = INFINITY;  // tracking error under which it may be healthy again [m]

  // Throws std::invalid_argument naming the first bad field:
  // 0 < degraded_below < healthy_above <= 1, dwells finite and >= 0,
  // 0 < track_error_healthy_m <= track_error_above_m.
  void validate() const;
};

// The monitor's state for one vehicle; the caller owns it (as the rest of
// this library, no hidden state).
struct HealthState {
  bool degraded = false;
  double below_since_s = NAN;  // first sample of the current run under degraded_below
  double above_since_s = NAN;  // first sample of the current run over healthy_above
};

// A change of the decision, and the estimate that caused it.
struct HealthDecision {
  double t_s = 0.0;            // the sample at which the dwell completed [s]
  bool degraded = false;       // the new decision
  double lambda_hat = 1.0;     // the estimate at that sample
  double since_s = 0.0;        // when the run of samples that decided began [s]
  double track_error_m = 0.0;  // the tracking error at that sample [m]
  // A degraded decision: the tracking error was over its threshold at the
  // deciding sample and the estimate was not under its own (else the
  // estimate decided, with or without the tracking error).
  bool by_track_error = false;
};

// One sample of lambda_hat, and of the tracking error [m], at time t_s
// (non-decreasing from call to call). Returns the decision when it changes
// at this sample, else nothing. A non-finite input is no evidence either way.
std::optional<HealthDecision> UpdateHealth(const HealthConfig& cfg, HealthState& s, double t_s, double lambda_hat,
                                           double track_error_m = 0.0);

}  // namespace raven::formation
