// Step: one physics step as a sequence of named stages, each in the file
// named for it (control.cpp, failures.cpp, rotors.cpp, crashes.cpp,
// separations.cpp); the watchdog, its test aid and the tracking-error
// figures are here.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "worlds/sim/internal/stage_timer.h"
#include "worlds/sim/internal/vehicle.h"

namespace raven::worlds {

void Simulation::step() {
  if (fault_) return;  // the watchdog stopped this mission; its state is not physics any more
  apply_injections();  // the scenario's `inject` entries due now (a testing aid)
  internal::StageTimer timer(profile_);
  sense();
  timer.lap(&StepProfile::sensors_s);
  update_commands();
  timer.lap(&StepProfile::outer_loop_s);
  control(timer);  // laps inner_law_s and mixer_trace_s
  record_traces();
  timer.lap(&StepProfile::mixer_trace_s);
  if (controller_rate_.due(step_)) trigger_phase_failures();
  timer.lap(&StepProfile::outer_loop_s);
  apply_propwash();
  timer.lap(&StepProfile::propwash_s);
  apply_failures();
  drive_rotors();
  timer.lap(&StepProfile::rotors_s);
  world_.step();
  propagate_models();
  ++step_;
  timer.lap(&StepProfile::physics_s);
  // The watchdog: a non-finite or runaway state ends the mission at this step.
  if ((fault_ = check_state())) return;
  check_crashes();
  check_down();
  check_room();
  timer.lap(&StepProfile::crashes_s);
  if (collision_rate_.due(step_)) {
    query_separations();
    timer.count(&StepProfile::separation_queries);
  }
  timer.lap(&StepProfile::separations_s);
  update_errors();
  timer.lap(&StepProfile::metrics_s);
  timer.count(&StepProfile::steps);
}

void Simulation::apply_injections() {
  const WorldSpec& w = spec_;
  if (w.inject.empty()) return;
  const long long now = std::llround(time_s() / w.dt_s);
  for (const InjectSpec& in : w.inject) {
    if (std::llround(in.time_s / w.dt_s) != now) continue;
    if (in.into == "abort") {
      // The process dies here, as a library's failed assertion would kill it
      // (tests of raven sweep's isolation of its missions).
      std::fprintf(stderr, "raven: inject: abort at t = %g s (a testing aid)\n", time_s());
      std::fflush(stderr);
      std::abort();
    }
    if (in.into == "force") {
      inject_force(in.vehicle, Eigen::Vector3d(0.0, 0.0, NAN));
    } else if (vehicles::InnerLoopState* s = mutable_inner_state(in.vehicle)) {
      // An adaptive parameter if the law has any, else the reference model.
      if (s->law.theta_hat.size() > 0)
        s->law.theta_hat(0, 0) = NAN;
      else if (s->law.x_m.size() > 0)
        s->law.x_m[0] = NAN;
      else
        s->u[0] = NAN;
    }
  }
}

std::optional<Fault> Simulation::check_state() const {
  const double t = time_s();
  const long long step = std::llround(t / spec_.dt_s);
  for (size_t i = 0; i < vehicles_.size(); ++i) {
    const Vehicle& v = *vehicles_[i];
    VehicleState& vs = vehicles_[i]->state;  // the law_good memo only (internal/vehicle.h)
    // A law state found good and not written since (the law runs at the
    // controller rate) is good again: read as hover_pd's absent state, which
    // CheckVehicle treats exactly as a law state without a bad entry. The
    // controller's output and rotor command, written only where control()
    // clears law_good, are good again too.
    const bool law_known_good = vs.law_good && !vs.law_exposed;
    const vehicles::InnerLoopState* law = law_known_good || !v.model.loop ? nullptr : &vs.loop;
    const VehicleReading r{v.body_state(), vs.rotors, vs.command_N, law, vs.control_U, vs.cmd, vs.law_good};
    if (auto f = CheckVehicle(static_cast<int>(i), spec_.vehicles[i].name, r, t, step)) return f;
    vs.law_good = true;
  }
  return std::nullopt;
}

// Each vehicle's distance from its command now, into the running figures
// (and the swarm's tracking error and departure radius, ch. 6).
void Simulation::update_errors() {
  for (size_t i = 0; i < vehicles_.size(); ++i) {
    const double e = (vehicles_[i]->state.cmd.head<3>() - vehicles_[i]->body_state().p_WB).norm();
    metrics_[i].max_position_error_m = std::max(metrics_[i].max_position_error_m, e);
    sq_error_sum_[i] += e * e;
    if (swarm_.enabled) {
      swarm_.tracking_error += e * e * spec_.dt_s;
      if (static_cast<int>(i) == swarm_.failed_vehicle && vehicles_[i]->state.failure_reported)
        swarm_.departure_radius_m = std::max(swarm_.departure_radius_m, e);
    }
  }
  ++error_samples_;
}

}  // namespace raven::worlds
