// The scenario: parsed from YAML into a WorldSpec (plain data with defaults
// for everything), validated with errors that name file:line:col and the
// field, then compiled into a running simulation by the runner.
#pragma once

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "formation/circle.h"
#include "formation/communication.h"
#include "formation/health.h"
#include "formation/mission.h"
#include "engine/wind.h"
#include "vehicles/aero.h"
#include "vehicles/dynamics.h"
#include "vehicles/inner_loop.h"
#include "vehicles/propwash.h"
#include "vehicles/quadrotor.h"

namespace raven::worlds {

// A scenario problem; what() is one line "file:line:col: error: ...".
class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RoomSpec {
  Eigen::Vector3d size_m{8.0, 8.0, 4.0};  // x, y extent centred on the origin; z height [m]
  bool walls = true;                      // four walls at +-size/2
};

struct ObstacleSpec {
  std::string name;
  std::string type = "pillar";                              // "pillar" (vertical cylinder on the floor) or "box"
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();     // pillar: base centre; box: centre [m]
  double radius_m = 0.15;                                   // pillar [m]
  double height_m = 3.0;                                    // pillar [m]
  Eigen::Vector3d size_m = Eigen::Vector3d::Constant(0.5);  // box full sides [m]
};

struct RatesSpec {
  double sensor_hz = 100.0;      // motion capture [Hz]
  double controller_hz = 100.0;  // inner loop [Hz]
  double log_hz = 100.0;         // time-series rows [Hz]
  double collision_hz = 100.0;   // FCL separation queries [Hz]
};

struct CrashSpec {
  double speed_mps = 2.0;  // a contact approached faster than this is a crash [m/s]
  double tilt_deg = 80.0;  // tilt beyond this is a crash [deg]
};

// A step in the command: from `time_s` on, fly to `position_m` at `yaw_rad`,
// moving the command there linearly over `ramp_s` (0: a step).
struct CommandStep {
  double time_s = 0.0;
  double ramp_s = 0.0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  double yaw_rad = 0.0;
};

struct ControllerSpec {
  std::string type = "hover_pd";  // hover_pd, or an inner loop: baseline, mrac, cmrac, apc, bgf, capc, tdr
  Eigen::Vector3d target_m = Eigen::Vector3d::Zero();  // position command before any step [m]
  bool target_set = false;                             // false: hold the initial position
  double target_yaw_rad = 0.0;                         // heading command [rad]
  std::vector<CommandStep> commands;                   // piecewise-constant steps, in time order
  vehicles::InnerLoopConfig inner;                     // gains of the thesis's inner loops
  // The gains every law starts from (the controller section's own keys),
  // and, per law with a tuning.<law> section, the gains that law flies with
  // (those keys over `base`): what `compare --inner` and `sweep --set`
  // fly the other laws with, and what ResolvedScenarioYaml writes.
  vehicles::InnerLoopConfig base;
  std::map<std::string, vehicles::InnerLoopConfig> tuning;
  std::string where;  // "file:line:col" of the controller section, for errors found later
};

struct VehicleSpec {
  std::string name;
  vehicles::QuadrotorParams params;
  Eigen::Vector3d position_m{0.0, 0.0, 1.0};  // initial position [m]
  double yaw_rad = 0.0;                       // initial heading [rad]
  ControllerSpec controller;
};

// The circle-around-the-pillar mission of ch. 6 (formation/circle.h).
struct FormationSpec {
  bool enabled = false;
  formation::CircleConfig circle;  // N, radius, height, omega, adaptive, alpha, beta, ...
  double start_s = 2.0;            // the vehicles hover on their slots until then [s]
  // The mission's rate rises from 0 to 1 over this long after the start, as
  // a smoothstep 3u^2 - 2u^3 (u = time since the start / ramp_s), so the
  // slots' velocity (omega r, 0.6 m/s in the flight test) is ramped, not
  // stepped: a peak acceleration of 1.5 omega r / ramp_s, 0.3 m/s^2 or 1.8
  // deg of tilt for the flight test's slots at 3 s. 0: a step, as (6.9)
  // is written. [s]
  double ramp_s = 3.0;
  // What each vehicle's outer loop hears (key formation.communication,
  // formation/communication.h). Default all-to-all: the law as
  // the thesis writes it.
  formation::CommConfig comm;
};

// The health-aware mission manager (key mission,
// formation/mission.h). Policy none (the default): the mission as written.
struct MissionSpec {
  formation::MissionConfig manager;
};

// The health monitor (key health, formation/health.h): each
// vehicle's decision healthy / degraded from its inner loop's collective
// health estimate. Absent: off, and a run's outputs are as before.
struct HealthSpec {
  bool enabled = false;
  formation::HealthConfig monitor;
};

struct CollisionSpec {
  bool dynamics = true;  // false: vehicles pass through each other and the obstacles (as the thesis's sims)
};

// The actuators (key actuators): the allocator's and motors' thrust limits
// and the motors' lag. Defaults: both on, except under dynamics: linear
// (the thesis's chapter 6 model (3.2) has neither).
struct ActuatorSpec {
  bool saturation = true;
  bool motor_lag = true;
};

// The air the vehicles fly in (keys aero and wind): the aerodynamics
// beyond thrust and drag torque (vehicles/aero.h) and the wind
// (engine/wind.h). Both off when absent: the thesis's models have neither.
struct AirSpec {
  vehicles::AeroConfig aero;
  engine::WindSpec wind;
};

struct OutputsSpec {
  bool timeseries = true;  // write timeseries.csv
  bool summary = true;     // write summary.json
  bool adaptive = false;   // also log every entry of each adaptive law's theta_hat and Lambda_hat
};

// Fault injection, for tests of the state watchdog (worlds/sim/watchdog.h): at
// `time_s`, a NaN goes into vehicle `vehicle`'s applied force ("force") or
// into its adaptive law's parameters ("controller"), or the process calls
// std::abort() ("abort": a mission that kills its process, for the tests of
// raven sweep's isolation of its missions).
struct InjectSpec {
  int vehicle = 0;
  double time_s = 0.0;
  std::string into = "force";
};

// Where a scenario came from: what reproduces it.
struct ScenarioOrigin {
  std::string source = "<string>";     // file the spec came from
  std::string text;                    // the scenario's text as read (recorded in summaries, to reproduce a run)
  std::string content_hash;            // FNV-1a 64 of `text`, 16 hex digits
  std::vector<std::string> overrides;  // the --set key=value strings applied to it
};

// The loop delay (keys delay, design_delay).
struct LoopDelaySpec {
  double delay_s = 0.0;          // controller output -> actuator delay [s]
  double design_delay_s = -1.0;  // delay the inner loops are designed for [s]; < 0: delay_s (key design_delay)
  // "file:line:col" of the key that sets the design delay (design_delay, else
  // delay; "" when neither is written), for errors the design finds later.
  std::string design_delay_where;
};

// The physics the vehicles fly in (keys gravity, dynamics, actuators, collisions).
struct PhysicsSpec {
  double gravity_mps2 = 9.81;  // [m/s^2]
  // How the vehicles' states are propagated (key dynamics; vehicles/dynamics.h).
  vehicles::Dynamics dynamics = vehicles::Dynamics::Bullet;
  // Under dynamics linear (key linear.frame): the tilts vector the thrust in
  // the frame of the vehicle's heading (`heading`), or in the world frame,
  // as (3.2) is written (`world`, the default). The inner loops act in the
  // frame the tilts act in.
  bool linear_heading_frame = false;
  // Whether the tilts act in the vehicle's heading frame (every dynamics but
  // linear with linear.frame world).
  bool tilts_in_heading_frame() const { return dynamics != vehicles::Dynamics::Linear || linear_heading_frame; }
  ActuatorSpec actuators;
  CollisionSpec collisions;
};

struct WorldSpec {
  ScenarioOrigin origin;
  std::string name;          // scenario name (file stem by default)
  double duration_s = 10.0;  // simulated time [s]
  double dt_s = 1e-3;        // physics step [s]
  uint64_t seed = 1;         // run seed; every random stream derives from it
  LoopDelaySpec loop_delay;
  PhysicsSpec physics;
  RoomSpec room;
  std::vector<ObstacleSpec> obstacles;
  RatesSpec rates;
  vehicles::SensorNoise noise;
  CrashSpec crash;
  std::vector<VehicleSpec> vehicles;
  int listed_vehicles = 0;
  std::string camera;  // default camera of videos: birdseye, perspective, follow:NAME ("" = birdseye)          //
                       // entries of the file's vehicles list (a formation may add more)
  std::vector<vehicles::FailureSpec> failures;
  std::vector<std::string> failure_time_where;  // per failure: file:line:col of its time key; "" when it has none
  FormationSpec formation;
  vehicles::PropwashConfig propwash;
  HealthSpec health;
  MissionSpec mission;
  OutputsSpec outputs;
  std::vector<InjectSpec> inject;  // testing aid: NaNs injected to exercise the watchdog
  AirSpec air;                     // aerodynamics and wind (keys aero, wind)
  // What the scenario asks for that it may, but that will not fly as it
  // reads (a failure that leaves a rotor unable to hold the heading), each
  // one line "file:line:col: warning: field: ...". `raven validate` and
  // `raven run` print them to stderr; they never stop a run.
  std::vector<std::string> warnings;
};

// Scenario files larger than this are refused unread [bytes].
constexpr size_t kMaxScenarioBytes = 1 << 20;

// FNV-1a 64 of a text, as 16 hex digits: a scenario's content hash.
std::string ContentHash(const std::string& text);

// Parses and validates YAML text. `source` names it in errors. `overrides`
// are "dotted.path=value" strings applied to the YAML tree before parsing
// (a list index is a number: vehicles.0.mass=0.6).
WorldSpec ParseScenario(const std::string& yaml_text, const std::string& source,
                        const std::vector<std::string>& overrides = {});
// The command (x, y, z [m], yaw [rad]) of a controller at time t, and, if
// asked, its horizontal velocity (world frame [m/s]: a ramp's while it moves,
// zero on a step or at rest).
Eigen::Vector4d CommandAt(const ControllerSpec& c, double t_s, Eigen::Vector2d* velocity_W = nullptr);

// The largest step in vehicle i's commanded horizontal velocity over the
// run [m/s]: where a ramp starts, turns into the next or stops, and a
// formation's omega r (its start without a ramp, the switches of (6.15)'s
// g), plus r times the bias's rate bound (up to 2 |omega|) when that rate is
// fed forward (bias_velocity). The gain rule's velocity case
// (vehicles/gain_rule.h) flies it when the controller's v_max is not set.
double CommandVelocityStep(const WorldSpec& w, size_t vehicle);

// The delay the inner loops are designed for: design_delay_s if set, else delay_s.
inline double DesignDelay(const WorldSpec& w) {
  return w.loop_delay.design_delay_s >= 0 ? w.loop_delay.design_delay_s : w.loop_delay.delay_s;
}

// The scenario as YAML with every key at its effective value: defaults
// filled in, the vehicle parameter set's values written out, the formation's
// vehicles listed one per slot, numbers in the shortest form that reads back
// to the same double. Parsed again it gives the same WorldSpec but for
// `source`, `text`, `content_hash`, `overrides` and the file:line:col
// records, so the run flies the same. `notes[i]` (when given) are comment
// lines written under vehicle i's controller (the simulation's gain rule).
std::string ResolvedScenarioYaml(const WorldSpec& w, const std::vector<std::vector<std::string>>& notes = {});

// A number in the shortest form (%.Ng; a whole number without exponent)
// that reads back to the same double.
std::string ShortestNumber(double v);

// Reads and parses a file; a missing or unreadable file is a ScenarioError.
WorldSpec LoadScenario(const std::string& path, const std::vector<std::string>& overrides = {});
// A scenario file's text as LoadScenario reads it: a regular file or a pipe,
// at most kMaxScenarioBytes (read no further; binary bytes are the parser's
// located error); else a
// ScenarioError "path:1:1: error: ...".
std::string ReadScenarioFile(const std::string& path);

}  // namespace raven::worlds
