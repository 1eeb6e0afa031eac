// Failures: when each of the scenario's failures takes effect (at its time,
// or when its vehicle's formation phase crosses theta_fail), and their
// effect on the rotors' effectiveness with the event that reports it. What
// a failure is and does: vehicles/failures.h.
#include <cmath>
#include <cstdio>

#include "worlds/sim/internal/vehicle.h"

namespace raven::worlds {

// Phase failures whose vehicle crossed theta_fail in the direction of motion
// since the last controller step take effect now (wrap-aware).
void Simulation::trigger_phase_failures() {
  const double t = time_s();
  const double dir = spec_.formation.circle.omega_radps > 0 ? 1.0 : -1.0;
  for (size_t i = 0; i < vehicles_.size(); ++i) {
    const Eigen::Vector3d& p = vehicles_[i]->state.meas.p_W;
    const double phase = std::atan2(p.y(), p.x());
    for (vehicles::ScheduledFailure& f : failures_) {
      if (f.spec.vehicle != static_cast<int>(i) || !f.status.pending || t < spec_.formation.start_s) continue;
      const double before =
          std::isnan(last_phase_[i]) ? NAN : std::remainder(last_phase_[i] - f.spec.phase_rad, 2 * M_PI);
      const double now = std::remainder(phase - f.spec.phase_rad, 2 * M_PI);
      if (!std::isnan(before) && dir * before < 0 && dir * now >= 0 && std::abs(now - before) < M_PI)
        vehicles::Trigger(f, t);
    }
    last_phase_[i] = phase;
  }
}

// Every vehicle's rotor effectiveness from the failures in effect now; the
// first time a vehicle has one, a "failure" event.
void Simulation::apply_failures() {
  const double t = time_s();
  for (size_t i = 0; i < vehicles_.size(); ++i) {
    VehicleState& s = vehicles_[i]->state;
    const bool failed = vehicles::ApplyFailures(failures_, static_cast<int>(i), t, s.rotors);
    if (!failed || s.failure_reported) continue;
    s.failure_reported = true;
    s.failure_time_s = t;
    if (static_cast<int>(i) == swarm_.failed_vehicle) swarm_.failure_time_s = t;
    const vehicles::Vec4& lambda = s.rotors.lambda;
    // Both names of a failure's size: lambda, what each rotor keeps, and the loss, 1 - lambda.
    char buf[160];
    std::snprintf(buf, sizeof buf, "effectiveness now [%.2f %.2f %.2f %.2f], loss [%.2f %.2f %.2f %.2f]", lambda[0],
                  lambda[1], lambda[2], lambda[3], 1 - lambda[0], 1 - lambda[1], 1 - lambda[2], 1 - lambda[3]);
    events_.push_back(Event{t, vehicles_[i]->model.spec->name, "failure", buf});
  }
}

}  // namespace raven::worlds
