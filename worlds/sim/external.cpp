// Your own controller: a user's function flying a vehicle in place of its
// built-in law (at the rotors, at the allocator, to attitude setpoints, or
// to position setpoints flown by the built-in law), what it will read at the next controller update, and
// failures injected while flying. The step itself is step.cpp's; a user's
// controller enters it in control() (control.cpp) at the controller rate,
// where the built-in laws do.
#include <algorithm>
#include <stdexcept>
#include <string>

#include "worlds/sim/internal/vehicle.h"

namespace raven::worlds {
namespace {

void CheckVehicle(int i, int n) {
  if (i < 0 || i >= n)
    throw std::out_of_range("vehicle " + std::to_string(i) + " does not exist (the world has " + std::to_string(n) +
                            (n == 1 ? " vehicle, index 0)" : " vehicles, indices 0-" + std::to_string(n - 1) + ")"));
}

}  // namespace

void Simulation::set_controller(int i, ActionLevel level, ControllerFn fn) {
  CheckVehicle(i, num_vehicles());
  VehicleState& s = vehicles_[i]->state;
  if (!fn) level = ActionLevel::kBuiltin;
  s.external.level = level;
  s.external.fn = level == ActionLevel::kBuiltin ? ControllerFn() : std::move(fn);
}

ActionLevel Simulation::action_level(int i) const {
  CheckVehicle(i, num_vehicles());
  return vehicles_[i]->state.external.level;
}

bool Simulation::control_due() const { return controller_rate_.due(step_); }

vehicles::Measurement Simulation::next_measurement(int i) const {
  CheckVehicle(i, num_vehicles());
  const Vehicle& v = *vehicles_[i];
  if (!sensor_rate_.due(step_)) return v.state.meas;
  // sense() at the next step draws from this stream in this state: a copy
  // draws the same numbers, and the body does not move before it.
  engine::RandomStream rng = v.state.noise_rng;
  return vehicles::Measure(v.body_state(), time_s(), spec_.noise, rng);
}

Eigen::Vector4d Simulation::next_command(int i, Eigen::Vector2d* velocity_W) const {
  CheckVehicle(i, num_vehicles());
  const Vehicle& v = *vehicles_[i];
  if (spec_.formation.enabled || !controller_rate_.due(step_)) {
    if (velocity_W) *velocity_W = v.state.cmd_motion.v_W;
    return v.state.cmd;
  }
  return CommandAt(v.model.spec->controller, time_s(), velocity_W);
}

void Simulation::fail(int i, int rotor, double lambda, double ramp_s) {
  CheckVehicle(i, num_vehicles());
  if (rotor < -1 || rotor > 3)
    throw std::out_of_range("rotor " + std::to_string(rotor) + " does not exist (0-3, or -1 for all four)");
  if (!(lambda >= 0.0 && lambda <= 1.0))
    throw std::invalid_argument("lambda " + std::to_string(lambda) +
                                ": the remaining effectiveness must be in [0, 1] (1 - lambda is the loss; 0: the "
                                "rotor lost)");
  if (!(ramp_s >= 0.0 && ramp_s <= 1e6))
    throw std::invalid_argument("ramp " + std::to_string(ramp_s) + " s: must be in [0, 1e6] s");
  vehicles::FailureSpec f;
  f.ramp_s = ramp_s;
  f.vehicle = i;
  f.rotor = rotor;
  f.lambda = lambda;
  f.time_s = time_s();
  failures_.push_back(vehicles::ScheduledFailure{f, vehicles::FailureStatus{false, f.time_s}});
  if (swarm_.failed_vehicle < 0) swarm_.failed_vehicle = i;
}

bool Simulation::external_control(Vehicle& v, double t_s) {
  const VehicleModel& m = v.model;
  VehicleState& s = v.state;
  ControllerInput in;
  in.vehicle = static_cast<int>(m.spec - spec_.vehicles.data());
  in.t_s = t_s;
  in.meas = s.meas;
  in.command = s.cmd;
  in.command_v_W = s.cmd_motion.v_W;
  const vehicles::Vec4 a = s.external.fn(in);
  if (s.external.level == ActionLevel::kPosition) {
    // A setpoint for the vehicle's own law, flown now (a finite one only:
    // a non-finite setpoint is the law's fault, as a diverged law's).
    s.cmd = a;
    s.cmd_motion.v_W.setZero();
    s.cmd_motion.a_W.setZero();
    return false;
  }
  vehicles::Vec4 T = vehicles::Vec4::Zero();  // set below wherever it is used
  if (s.external.level == ActionLevel::kAttitude) {
    const vehicles::Vec4 U = vehicles::AttitudePd(m.rotors, vehicles::HoverPdGains{}, s.meas, a);
    s.control_U = U;
    if (U.allFinite()) T = vehicles::Mix(m.rotors, U);
  } else if (s.external.level == ActionLevel::kRotorThrusts) {
    T = a;
    if (m.rotors.saturation) T = T.cwiseMax(0.0).cwiseMin(m.rotors.max_thrust_N);
    s.control_U = vehicles::Unmix(m.rotors, a);
  } else {
    s.control_U = a;
    if (a.allFinite()) T = vehicles::Mix(m.rotors, a);
  }
  if (s.control_U.allFinite() && a.allFinite()) {
    s.command_N = T;
  } else if (!s.fault_reported) {
    s.fault_reported = true;
    events_.push_back(
        Event{t_s, m.spec->name, "controller_fault", "non-finite control output; holding the last command"});
  }
  return true;
}

}  // namespace raven::worlds
