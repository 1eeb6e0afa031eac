// How a vehicle's state is propagated: the Bullet rigid body, or
// the thesis's own models, (3.1) and (3.2), integrated here. Everything else
// (sensors, delay, loops, rotors, failures, prop-wash, separations, outputs)
// is the same under every dynamics; only the step from one BodyState to the
// next changes.
//
//   bullet     a Bullet rigid body (engine/physics_world.h): full 3-D rigid
//              body dynamics, contact with the floor, walls, pillars and,
//              with collisions.dynamics, the other vehicles.
//   nonlinear  (3.1): the "simple rigid-body model which assumes low speeds":
//              translation under the rotated collective thrust, and Euler-angle
//              accelerations with the body rates taken as the Euler rates,
//                phi''   = theta' psi' (Iy - Iz)/Ix + tau_x / Ix,
//                theta'' = phi' psi' (Iz - Ix)/Iy + tau_y / Iy,
//                psi''   = phi' theta' (Ix - Iy)/Iz + tau_z / Iz,
//              where tau holds L U2, L U3, U4 and the rotors' gyroscopic
//              term J_R Omega_R (rotor.h's wrench). RK4 over each step with
//              the wrench held.
//   linear     (3.2) about hover: x'' = g theta, y'' = -g phi in the world
//              frame, as (3.2) is written (the heading enters only psi's own
//              row), or, with the heading frame (scenario key linear.frame:
//              heading), in the frame of the measured heading psi, where
//              Raven's inner loops then act too; z'' = (U1 - m g)/m, phi'' = tau_x / Ix, theta'' = tau_y / Iy,
//              psi'' = tau_z / Iz with tau from the rotors' thrusts and drag
//              only (no gyroscopic or spin-up torque), integrated exactly
//              over each step (the inputs are held, so every state is a
//              polynomial in time).
//
// Under nonlinear and linear there is no contact dynamics: the floor (z = 0)
// stops a vehicle whose collision box reaches it (the impact speed is
// reported so the simulation can call it a crash, as Bullet's contact would
// be), and walls, pillars and other vehicles are collision events only.
#pragma once

#include <string>

#include <Eigen/Geometry>

#include "engine/physics_world.h"
#include "vehicles/quadrotor_params.h"
#include "vehicles/rotor.h"

namespace raven::vehicles {

enum class Dynamics { Bullet, Nonlinear, Linear };
const char* DynamicsName(Dynamics d);  // "bullet", "nonlinear", "linear"
// Throws std::invalid_argument "unknown dynamics 'x' (bullet, nonlinear, linear)".
Dynamics DynamicsFromName(const std::string& name);

// The state of a vehicle under nonlinear or linear: position and velocity
// (world frame), Euler angles (ZYX: roll, pitch, yaw) and their rates.
struct ModelState {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();      // [m]
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();      // [m/s]
  Eigen::Vector3d rpy = Eigen::Vector3d::Zero();      // phi, theta, psi [rad]
  Eigen::Vector3d rpy_dot = Eigen::Vector3d::Zero();  // [rad/s]
};

// At rest at p_W with heading yaw.
ModelState MakeModelState(const Eigen::Vector3d& p_W, double yaw_rad);

// The same state as a rigid body's: orientation from the Euler angles, and
// the angular velocity a rigid body with these Euler rates has (the exact
// kinematic map; under (3.1) and (3.2) the rates themselves stand for the
// body rates, which agree with it to first order about level).
engine::BodyState ToBodyState(const ModelState& s);

// The rotors' wrench as force along body z and torque about the centre of
// mass, both body frame. `full`: with the rotors' gyroscopic and spin-up
// torque (nonlinear); else thrust and drag torque only (linear).
struct BodyWrench {
  double thrust_N = 0.0;                            // U1 [N]
  Eigen::Vector3d tau_B = Eigen::Vector3d::Zero();  // [N m]
};
BodyWrench Resultant(const RotorSetModel& m, const RotorWrench& w, bool full);

// One step of (3.1) (RK4, wrench held) and of (3.2) (exact, wrench held),
// with an extra world-frame force (an injected one; zero normally).
// heading_frame: (3.2)'s thrust vectoring in the frame of the heading at the
// step's start; false: in the world frame, as (3.2) is written.
void StepNonlinear(const QuadrotorParams& p, double g_mps2, const BodyWrench& w, const Eigen::Vector3d& f_W,
                   double dt_s, ModelState& s);
void StepLinear(const QuadrotorParams& p, double g_mps2, const BodyWrench& w, const Eigen::Vector3d& f_W, double dt_s,
                ModelState& s, bool heading_frame = false);

// The floor at z = 0 for a model vehicle whose collision box (half height h)
// reaches it: the vehicle rests on it (z = h, no vertical, horizontal or
// angular motion, level attitude kept as it was). Returns the speed at which
// it came down onto the floor [m/s], or 0 if it did not touch it.
double StopAtFloor(double half_height_m, ModelState& s);

}  // namespace raven::vehicles
