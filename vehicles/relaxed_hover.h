// Relaxed hover: the equilibria of a quadrotor that has lost one rotor (or
// one opposite pair) and gives up yaw (Mueller and D'Andrea, "Stability and
// control of a quadrocopter despite the complete loss of one, two, or three
// propellers", ICRA 2014; "Relaxed hover solutions for multicopters:
// application to algorithmic redundancy and novel vehicles", IJRR 2016).
//
// The vehicle turns at a constant body rate w = (p, q, r) about an axis n
// fixed in the body that points along the world's vertical. In their terms
// (the equilibrium conditions of the relaxed hover):
//   - the angular acceleration is zero: the rotors' torques (thrust moments,
//     drag torques, the gyroscopic torque of their angular momentum) and the
//     aerodynamic torque balance w x (I w);
//   - w is parallel to n;
//   - the thrust's component along n carries the weight, (sum f_i) n_z = m g
//     (with the aerodynamic force along n added). The component normal to n
//     turns with the body about the vertical: the centre of mass flies a
//     circle of radius |f_perp| / (m |w|^2) about a fixed point.
// The drag torques of the remaining rotors are not balanced by the others;
// the yaw rate settles where the rotor drag's damping (vehicles/aero.h)
// carries them, so there is no relaxed hover without `aero:`.
//
// With rotor k lost its two neighbours fly at one thrust f (by symmetry;
// Mueller and D'Andrea make the same choice) and the opposite rotor at
// rho f; rho = 0 is the two-rotor relaxed hover, the solution left when an
// opposite pair is lost. Each quantity is computed with Raven's own rotor,
// aerodynamic and rigid-body terms (AngularAcceleration), so the solution is
// an equilibrium of the simulated vehicle, not of a simplified model.
#pragma once

#include <array>
#include <string>

#include <Eigen/Core>

#include "vehicles/aero.h"
#include "vehicles/rotor.h"

namespace raven::vehicles {

struct RelaxedHover {
  bool feasible = false;
  std::string why;                                 // infeasible: the reason; feasible: ""
  std::array<bool, 4> lost{};                      // the rotors given up (commanded 0)
  double rho = 0.0;                                // opposite rotor's thrust over a neighbour's
  Vec4 thrust_N = Vec4::Zero();                    // each rotor's thrust [N]
  Eigen::Vector3d w_B = Eigen::Vector3d::Zero();   // body rates p, q, r [rad/s]
  Eigen::Vector3d n_B = Eigen::Vector3d::UnitZ();  // the world's vertical in the body frame (unit)
  double tilt_rad = 0.0;                           // angle between n_B and the body z axis [rad]
  double orbit_radius_m = 0.0;                     // radius of the centre of mass's circle [m]
  double margin = 0.0;                             // 1 - (largest thrust) / T_max [-]
  double residual = 0.0;                           // |angular acceleration| at the solution [rad/s^2]
};

// The body's angular acceleration [rad/s^2] at rates w_B, in still air at
// rest, with the rotors in steady state at healthy thrusts thrust_N and
// effectiveness lambda: Raven's StepRotors (drag, gyroscopic torque), the
// thrusts' moments at the hubs, Aerodynamics (when aero is non-null) and
// the rigid body's -w x (I w), over the diagonal inertia.
Eigen::Vector3d AngularAcceleration(const RotorSetModel& m, const AeroCoefficients* aero, const Vec4& thrust_N,
                                    const Vec4& lambda, const Eigen::Vector3d& w_B);
// The total force on the body in the body frame [N] in the same state (thrusts and aerodynamic force).
Eigen::Vector3d BodyForce(const RotorSetModel& m, const AeroCoefficients* aero, const Vec4& thrust_N,
                          const Vec4& lambda, const Eigen::Vector3d& w_B);

// The relaxed hover with the given rotors lost and opposite ratio rho
// (ignored when the opposite rotor is lost too). Supported: one rotor, or
// one opposite pair; anything else is infeasible with the reason. Also
// infeasible: a thrust beyond T_max, a tilt beyond max_tilt_rad, no
// convergence. aero: the coefficients (null: none, which leaves the spin
// unbounded).
RelaxedHover SolveRelaxedHover(const RotorSetModel& m, const AeroCoefficients* aero, const std::array<bool, 4>& lost,
                               double rho, double max_tilt_rad = 60.0 * M_PI / 180.0);

// The relaxed hover a law should fly: the feasible solution over rho in
// {0, 0.01, ..., 1} with the most thrust margin left (the control
// authority); for a lost pair, the two-rotor one. Infeasible (the two-rotor
// solution's reason) when none is.
RelaxedHover BestRelaxedHover(const RotorSetModel& m, const AeroCoefficients* aero, const std::array<bool, 4>& lost,
                              double max_tilt_rad = 60.0 * M_PI / 180.0);

}  // namespace raven::vehicles
