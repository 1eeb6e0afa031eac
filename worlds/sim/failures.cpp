// Failures: when each of the scenario's failures takes effect (at its time,
// or when its vehicle's formation phase crosses theta_fail), and their
// effect on the rotors' effectiveness with the event that reports it. What
// a failure is and does: vehicles/failures.h.
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "worlds/sim/internal/vehicle.h"

namespace raven::worlds {

namespace {

// Whether a phase going from `last` (NaN: none yet) to `now` crossed
// `target` in direction `dir` (wrap-aware).
bool Crossed(double last, double now, double target, double dir) {
  const double before = std::isnan(last) ? NAN : std::remainder(last - target, 2 * M_PI);
  const double after = std::remainder(now - target, 2 * M_PI);
  return !std::isnan(before) && dir * before < 0 && dir * after >= 0 && std::abs(after - before) < M_PI;
}

}  // namespace

// Phase failures whose vehicle crossed theta_fail in the direction of motion
// since the last controller step take effect now. A held first failure
// (hold_first_failure) tests each of its phases instead.
void Simulation::trigger_phase_failures() {
  const double t = time_s();
  const double dir = spec_.formation.circle.omega_radps > 0 ? 1.0 : -1.0;
  for (size_t i = 0; i < vehicles_.size(); ++i) {
    const Eigen::Vector3d& p = vehicles_[i]->state.meas.p_W;
    const double phase = std::atan2(p.y(), p.x());
    for (size_t k = 0; k < failures_.size(); ++k) {
      vehicles::ScheduledFailure& f = failures_[k];
      if (f.spec.vehicle != static_cast<int>(i) || !f.status.pending || t < spec_.formation.start_s) continue;
      if (k == 0 && held_) {
        for (size_t j = 0; j < held_->phases.size() && !held_->taken; ++j)
          if (!held_->crossed[j] && Crossed(last_phase_[i], phase, held_->phases[j], dir)) {
            held_->crossed[j] = 1;
            held_->on_cross(static_cast<int>(j));
          }
        continue;
      }
      if (Crossed(last_phase_[i], phase, f.spec.phase_rad, dir)) vehicles::Trigger(f, t);
    }
    last_phase_[i] = phase;
  }
  if (held_ && held_->taken) {
    // Only the first failure's status is read by the trigger, and only for
    // itself: taking it after the loop is taking it where it was tested.
    vehicles::FailureSchedule schedule;
    schedule.reserve(failures_.size());
    schedule.push_back(vehicles::MakeFailureSchedule({*held_->taken}).front());
    for (size_t k = 1; k < failures_.size(); ++k) schedule.push_back(failures_[k]);
    failures_ = std::move(schedule);
    vehicles::Trigger(failures_[0], t);
    held_.reset();
  }
}

void Simulation::hold_first_failure(std::vector<double> phases, std::function<void(int)> on_cross) {
  if (failures_.empty() || std::isnan(failures_[0].spec.phase_rad) || step_ != 0)
    throw std::logic_error("hold_first_failure: the first failure must be at a phase, before the first step");
  held_ = HeldFailure{std::move(phases), {}, std::move(on_cross), std::nullopt};
  held_->crossed.assign(held_->phases.size(), 0);
}

void Simulation::take_first_failure(const vehicles::FailureSpec& f, uint64_t seed) {
  if (!held_ || f.vehicle != failures_[0].spec.vehicle || std::isnan(f.phase_rad))
    throw std::logic_error("take_first_failure: no held failure of that vehicle");
  held_->taken = f;
  spec_.failures[0] = f;
  spec_.seed = seed;
  for (size_t i = 0; i < vehicles_.size(); ++i)
    vehicles_[i]->state.noise_rng = engine::RandomStream(seed, "sensor_noise/" + std::to_string(i));
  if (formation_.comm_limited) formation_.comm_rng.seed(engine::StreamSeed(seed, "comm_drop"));
}

// Every vehicle's rotor effectiveness from the failures in effect now; the
// first time a vehicle has one, a "failure" event.
void Simulation::apply_failures() {
  const double t = time_s();
  for (size_t i = 0; i < vehicles_.size(); ++i) {
    VehicleState& s = vehicles_[i]->state;
    const bool failed = vehicles::ApplyFailures(failures_, static_cast<int>(i), t, s.rotors);
    // A fault-tolerant loop (controller type ftc) knows of the failure when
    // it happens and takes over if it leaves a rotor unable to hold the
    // heading; with takeover: estimate it is told nothing (control.cpp).
    const VehicleModel& vm = vehicles_[i]->model;
    if (failed && vm.loop && vm.loop->config.ftc.enabled && !vehicles::DetectsLoss(*vm.loop) && !s.loop.ftc_model &&
        !s.crashed) {
      const std::string took =
          vehicles::EngageFtc(*vm.loop, s.loop, s.rotors.lambda, vm.aero ? &vm.aero_c : nullptr, t);
      if (!took.empty()) events_.push_back(Event{t, vm.spec->name, "ftc", took});
    }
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
