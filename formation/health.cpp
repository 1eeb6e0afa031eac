#include "formation/health.h"
#include "formation/internal/bad_field.h"

#include <cstdio>
#include <stdexcept>
#include <string>

namespace raven::formation {
using internal::Bad;
using internal::Num;

void HealthConfig::validate() const {
  if (!(degraded_below > 0.0) || !(degraded_below < 1.0))
    Bad("degraded_below", "must be in (0, 1), got " + Num(degraded_below));
  if (!(healthy_above > degraded_below) || !(healthy_above <= 1.0))
    Bad("healthy_above", "must be in (degraded_below = " + Num(degraded_below) + ", 1], got " + Num(healthy_above));
  if (!(dwell_s >= 0.0) || !std::isfinite(dwell_s)) Bad("dwell_s", "must be >= 0 and finite, got " + Num(dwell_s));
  if (!(clear_dwell_s >= 0.0) || !std::isfinite(clear_dwell_s))
    Bad("clear_dwell_s", "must be >= 0 and finite, got " + Num(clear_dwell_s));
  if (!(track_error_above_m > 0.0))
    Bad("track_error_above_m", "must be > 0 (infinite: off), got " + Num(track_error_above_m));
  if (!(track_error_healthy_m > 0.0) || !(track_error_healthy_m <= track_error_above_m))
    Bad("track_error_healthy_m",
        "must be in (0, track_error_above_m = " + Num(track_error_above_m) + "], got " + Num(track_error_healthy_m));
}

std::optional<HealthDecision> UpdateHealth(const HealthConfig& cfg, HealthState& s, double t_s, double lambda_hat,
                                           double track_error_m) {
  if (!std::isfinite(lambda_hat) || !std::isfinite(track_error_m)) {  // no evidence: both runs start again
    s.below_since_s = s.above_since_s = NAN;
    return std::nullopt;
  }
  // The current runs of samples on each side of the band.
  const bool off_track = track_error_m > cfg.track_error_above_m;
  if (lambda_hat < cfg.degraded_below || off_track) {
    if (std::isnan(s.below_since_s)) s.below_since_s = t_s;
  } else {
    s.below_since_s = NAN;
  }
  if (lambda_hat > cfg.healthy_above && track_error_m < cfg.track_error_healthy_m) {
    if (std::isnan(s.above_since_s)) s.above_since_s = t_s;
  } else {
    s.above_since_s = NAN;
  }
  const double since = s.degraded ? s.above_since_s : s.below_since_s;
  const double dwell = s.degraded ? cfg.clear_dwell_s : cfg.dwell_s;
  // kSlack: sample times are sums of steps, so a dwell of 0.5 s at 100 Hz
  // completes at the 51st sample, not one later for a rounding.
  constexpr double kSlack = 1e-9;  // [s]
  if (std::isnan(since) || t_s - since < dwell - kSlack) return std::nullopt;
  s.degraded = !s.degraded;
  // by_track_error: the tracking error decided (the estimate was not below its threshold).
  return HealthDecision{t_s,   s.degraded,    lambda_hat,
                        since, track_error_m, s.degraded && off_track && !(lambda_hat < cfg.degraded_below)};
}

}  // namespace raven::formation
