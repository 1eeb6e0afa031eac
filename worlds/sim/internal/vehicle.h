// One vehicle of a Simulation, shared by the simulation's stage files
// (worlds/sim/*.cpp). Internal: included by worlds/sim/ only.
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "engine/delay_line.h"
#include "engine/physics_world.h"
#include "engine/random.h"
#include "formation/health.h"
#include "vehicles/aero.h"
#include "vehicles/dynamics.h"
#include "vehicles/inner_loop.h"
#include "vehicles/quadrotor.h"
#include "worlds/sim/simulation.h"

namespace raven::worlds {

// A vehicle's constant part, fixed when the world is compiled (as
// controllers/ splits Config -> Model -> State, and MuJoCo mjModel/mjData).
struct VehicleModel {
  const VehicleSpec* spec = nullptr;  // points into the Simulation's own WorldSpec
  vehicles::RotorSetModel rotors;
  std::unique_ptr<const vehicles::InnerLoopModel> loop;  // the thesis's inner loop (null: hover_pd)
  vehicles::Dynamics dynamics = vehicles::Dynamics::Bullet;
  engine::BodyHandle body;  // its Bullet body (bullet dynamics only; else invalid)
  int collision_id = -1;
  double bound_radius_m = 0.0;        // bounding sphere of the collision shape about the body origin [m]
  double hub_offset_m = 0.0;          // the farthest rotor hub from the body origin (prop-wash's hull) [m]
  bool aero = false;                  // the scenario's aero section is on
  vehicles::AeroCoefficients aero_c;  // its coefficients for this vehicle
};

// Under nonlinear and linear dynamics (vehicles/dynamics.h): the state the
// model propagates, the rotors' wrench of this step (and a force injected
// into it, world frame), and the speed of a touch-down on the floor in the
// last step (0: none). Unused under bullet dynamics.
struct ModelDynamicsState {
  vehicles::ModelState body;
  vehicles::BodyWrench wrench;
  Eigen::Vector3d extra_force_W = Eigen::Vector3d::Zero();
  double floor_impact_mps = 0.0;
};

// A controller of the user's (Simulation::set_controller): its level and
// function (kBuiltin: Raven's own loop flies the vehicle).
struct ExternalController {
  ActionLevel level = ActionLevel::kBuiltin;
  ControllerFn fn;
};

// What a step of the run changes.
struct VehicleState {
  vehicles::RotorSetState rotors;
  vehicles::Measurement meas;
  vehicles::Vec4 command_N = vehicles::Vec4::Zero();  // latest controller output (rotor thrusts)
  vehicles::Vec4 control_U =
      vehicles::Vec4::Zero();  // that output before mixing, finite or not (the watchdog reads it)
  vehicles::Vec4 applied_N = vehicles::Vec4::Zero();  // what reached the motors this step
  formation::HealthState health;                      // the health monitor's (key health)
  engine::DelayLine<vehicles::Vec4> delay;            // the commands on their way to the motors
  engine::RandomStream noise_rng;
  vehicles::InnerLoopState loop;                  // the inner loop's state (unused for hover_pd)
  Eigen::Vector4d cmd = Eigen::Vector4d::Zero();  // x, y, z [m], yaw [rad] now
  struct CommandMotion {
    Eigen::Vector2d v_W = Eigen::Vector2d::Zero();  // horizontal velocity [m/s] (a ramp's, a slot's)
    Eigen::Vector2d a_W = Eigen::Vector2d::Zero();  // horizontal acceleration [m/s^2] (a slot's centripetal one)
  } cmd_motion;                                     // the command's motion, fed forward
  std::vector<TraceSample> trace;                   // at the controller rate
  bool crashed = false;
  bool down = false;         // crashed, or resting on the floor while commanded to fly (crashes.cpp)
  double low_since_s = NAN;  // start of the current stretch on the floor under a flight command [s]
  bool failure_reported = false;
  double failure_time_s = NAN;  // when failure_reported became true [s]
  double track_error_m = 0.0;   // |measured position - command| at the last trace sample [m]
  bool fault_reported = false;
  // The watchdog's memo of the inner loop's state (step.cpp, check_state):
  // law_good once a check found it good, cleared whenever the law runs
  // (control.cpp, before it writes control_U and command_N); law_exposed once
  // mutable_inner_state() handed it out, after which it is checked every step.
  // While law_good and not exposed, the state is the one already found good,
  // so the check of it is skipped; while law_good, control_U and command_N
  // are too.
  bool law_good = false;
  bool law_exposed = false;
  Eigen::Vector3d injected_force_B = Eigen::Vector3d::Zero();  // inject_force(), for one step
  bool force_injected = false;
  ModelDynamicsState modelled;  // under nonlinear and linear dynamics
  ExternalController external;  // a controller of the user's (Simulation::set_controller)

  // The delay line full of hover thrust and vehicle `index`'s noise stream.
  VehicleState(const VehicleSpec& s, const WorldSpec& w, int delay_steps, int index)
      : delay(delay_steps, vehicles::Vec4::Constant(s.params.mass_kg * w.physics.gravity_mps2 / 4.0)),
        noise_rng(w.seed, "sensor_noise/" + std::to_string(index)) {}
};

// One vehicle of the simulation: its model, never changed after compile,
// its state, and its rigid-body state as of the last physics step.
struct Simulation::Vehicle {
  const VehicleModel model;
  VehicleState state;

  Vehicle(VehicleModel m, VehicleState s, const engine::PhysicsWorld& world)
      : model(std::move(m)), state(std::move(s)) {
    read_body(world);
  }

  // Its rigid-body state under any dynamics: Bullet's body, or the model's
  // state as a rigid body's. Read once per physics step (read_body) and
  // used by every stage of the next, which read it several times each; the
  // state changes only in the physics step (world.step(), propagate_models).
  const engine::BodyState& body_state() const { return body_; }
  void read_body(const engine::PhysicsWorld& world) {
    body_ = model.dynamics == vehicles::Dynamics::Bullet ? world.state(model.body)
                                                         : vehicles::ToBodyState(state.modelled.body);
  }

 private:
  engine::BodyState body_;
};

namespace internal {

// The pose of a body as an isometry (for FCL).
inline Eigen::Isometry3d Pose(const engine::BodyState& s) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = s.q_WB.toRotationMatrix();
  X.translation() = s.p_WB;
  return X;
}

}  // namespace internal
// The largest |e_j - mean(e_j)| over a record of inner-loop errors e.
Eigen::VectorXd NoisePeak(const std::vector<Eigen::VectorXd>& e);

// The largest |e_j - mean(e_j)| of each inner-loop error component in a no-failure hover
// of vehicle `v` alone, flown under world `w`'s physics, noise and delay
// (worlds/sim/hover_noise.cpp); cached per distinct vehicle and loop.
Eigen::VectorXd HoverErrorNoise(const WorldSpec& w, const VehicleSpec& v);

}  // namespace raven::worlds
