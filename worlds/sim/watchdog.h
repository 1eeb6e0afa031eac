// The state watchdog. After every physics step it reads each vehicle's body
// state, rotor state, rotor command and adaptive-law state; a NaN, an
// infinity or a value past one of the bounds below is a numerical fault,
// and the simulation stops at that step (Simulation::fault()); `raven run`
// then writes fault.json next to the time series and exits with code 3.
// The simulation hands each vehicle to CheckVehicle: this file knows
// nothing of the simulation.
//
// Fault injection, to test the watchdog end to end: the scenario key
// `inject` (a list of {vehicle, time, into: force | controller | abort}) puts
// a NaN into a vehicle's applied force or into its adaptive law's parameters
// at that time, or (abort) calls std::abort() then, as a library's failed
// assertion would. It is a testing aid, never part of a real mission.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/physics_world.h"
#include "vehicles/inner_loop.h"
#include "vehicles/quadrotor_params.h"
#include "vehicles/rotor.h"

namespace raven::worlds {

// Logged rows kept for a fault's diagnosis (fault.json's "last_states").
constexpr size_t kFaultRows = 20;

// Bounds past which a value is a numerical fault, not physics (README.md,
// "Numerical faults"). Each applies to the absolute value of every entry.
struct WatchBounds {
  double position_m = 1e3;                       // position per axis (rooms are a few metres)
  double velocity_mps = 1e3;                     // linear velocity per axis
  double rate_radps = 1e4;                       // angular velocity per axis
  double thrust_N = vehicles::kMaxRotorThrustN;  // rotor thrust (state and command) and rotor speed / 10 per rotor
  double parameter = 1e9;  // any entry of an adaptive law's state (theta_hat, Lambda_hat, x_m, Gamma, filters)
};

struct Fault {
  int vehicle = -1;  // index in the scenario's vehicle list
  std::string vehicle_name;
  std::string variable;  // e.g. "velocity.z", "rotor_command.T2", "controller.theta_hat(3,0)"
  double value = 0.0;    // the offending value (NaN, +-inf or past the bound)
  double bound = 0.0;    // the bound it broke (inf: it was not finite)
  double t_s = 0.0;      // simulated time of the step that produced it [s]
  long long step = 0;    // physics step
  // One line: "vehicle q1: controller.theta_hat(0,0) = nan at t = 0.5 s (step 500)".
  std::string describe() const;
};

// What the watchdog reads of one vehicle after a step.
struct VehicleReading {
  const engine::BodyState& body;
  const vehicles::RotorSetState& rotors;
  const vehicles::Vec4& rotor_command;    // thrusts last commanded by the controller [N]
  const vehicles::InnerLoopState* inner;  // the adaptive law's state; null for hover_pd
  // The controller's last output U1..U4 (collective thrust and torques, before
  // mixing; hover_pd's too) and the command it flew to (x, y, z, yaw): a
  // non-finite output or a command past the position bound is a fault, not
  // an event a run ends "ok" with.
  const vehicles::Vec4& control_output;
  const Eigen::Vector4d& command;
  // rotor_command and control_output are those a check already found good
  // (they change only when the controller runs): not read again.
  bool outputs_known_good = false;
};

// The first bad entry of vehicle `index` (named `name`) at time t_s, step
// `step`, if any.
std::optional<Fault> CheckVehicle(int index, const std::string& name, const VehicleReading& v, double t_s,
                                  long long step, const WatchBounds& bounds = {});

// The one policy for numbers in the JSON files Raven writes:
// - a figure of a run that does not exist (NaN: no failure, no crash; or
//   the 1e300 of "never measured") is null: FigureJson;
// - a value something actually computed, however wrong (fault.json's
//   offending value and last states), is itself when finite, else the
//   string "nan", "inf" or "-inf": NumberJson.
// - a figure is written to 15 significant digits, so that a time summed
//   step by step reads 5.79, not 5.790000000000001 (the 16th and 17th
//   digits are the float noise of the sum, not information): Tidy.
nlohmann::json NumberJson(double v);
inline double Tidy(double v) {
  if (!std::isfinite(v)) return v;
  char b[32];
  std::snprintf(b, sizeof b, "%.15g", v);
  return std::strtod(b, nullptr);
}
inline nlohmann::json FigureJson(double v) {
  return std::isfinite(v) && std::abs(v) < 1e299 ? nlohmann::json(Tidy(v)) : nlohmann::json();
}

}  // namespace raven::worlds
