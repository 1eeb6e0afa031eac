// Rotor model, mixer and failure injection for the "+" quadrotor.
//
// Each rotor: commanded thrust -> saturation [0, T_max] -> first-order motor
// lag (time constant tau_m, exact discretisation) -> effective thrust
// Lambda * T. It also produces a drag torque about its axis (k_Q/k_T times its
// effective thrust, against its spin), the reaction torque of its own spin-up
// (J_R dOmega/dt), and the gyroscopic torque of its angular momentum, the
// J_R Omega_R terms of (3.1).
#pragma once

#include <array>

#include <Eigen/Core>

#include "vehicles/quadrotor_params.h"

namespace raven::vehicles {

using Vec4 = Eigen::Vector4d;

// Constant model of one vehicle's rotor set, derived from its parameters.
struct RotorSetModel {
  QuadrotorParams params;
  double g_mps2 = 9.81;
  double max_thrust_N = 0.0;           // one rotor's limit [N]
  double thrust_coeff = 0.0;           // k_T in T = k_T Omega^2 [N s^2]
  std::array<Eigen::Vector3d, 4> p_B;  // rotor hubs in the body frame [m]
  std::array<double, 4> spin{};        // +1 counter-clockwise seen from above, -1 clockwise
  // The actuators as the scenario's `actuators:` asks: thrust
  // limited to [0, max_thrust_N] by the allocator and the motors, and the
  // motors' first-order lag (params.motor_tau_s). The linear model (3.2)
  // of the thesis's chapter 6 has neither; off, a rotor makes exactly (and
  // at once) the thrust commanded, negative included.
  bool saturation = true;
  bool motor_lag = true;

  static RotorSetModel FromParams(const QuadrotorParams& p, double g_mps2);
};

// Mutable rotor state.
struct RotorSetState {
  Vec4 thrust_N = Vec4::Zero();     // healthy (pre-Lambda) thrust [N]
  Vec4 speed_radps = Vec4::Zero();  // rotor speeds [rad/s]
  Vec4 lambda = Vec4::Ones();       // loss of effectiveness, 1 = healthy
  Vec4 wake = Vec4::Ones();         // thrust factor from other vehicles' prop-wash, 1 = clean air
  Vec4 effective_thrust() const { return lambda.cwiseProduct(wake).cwiseProduct(thrust_N); }
};

// Rotor state in equilibrium at the given (healthy) thrusts.
RotorSetState SteadyRotors(const RotorSetModel& m, const Vec4& thrust_N);

// Forces and torques on the body from the rotors, body frame.
struct RotorWrench {
  std::array<Eigen::Vector3d, 4> f_B;               // thrust of each rotor, at p_B[i] [N]
  Eigen::Vector3d tau_B = Eigen::Vector3d::Zero();  // drag + spin-up + gyroscopic [N m]
};

// Advances the motors by dt toward the commanded thrusts, then returns the
// wrench. w_B: body angular velocity [rad/s], for the gyroscopic term.
RotorWrench StepRotors(const RotorSetModel& m, const Vec4& thrust_cmd_N, const Eigen::Vector3d& w_B, double dt_s,
                       RotorSetState& s);

// Mixer between U = (U1 collective [N], U2 roll [N], U3 pitch [N], U4 yaw [N m])
// and rotor thrusts, "+" layout (3.1): U2 = T2 - T4, U3 = T3 - T1,
// U4 = c (T1 + T3 - T2 - T4), so that phi'' = L U2 / Ixx, theta'' = L U3 / Iyy.
Vec4 Unmix(const RotorSetModel& m, const Vec4& thrust_N);
// Exact inverse of Unmix (may give thrusts outside [0, T_max]).
Vec4 MixUnclamped(const RotorSetModel& m, const Vec4& U);
// The onboard rate damping (QuadrotorParams::onboard_rate_gain): adds
// -k (p, q) and -k_r r to the roll, pitch and yaw parts of thrusts T.
// With the onboard attitude stiffness (onboard_attitude_gain), also adds
// -k_a (roll, pitch) [rad] to the roll and pitch parts.
Vec4 OnboardDamping(const RotorSetModel& m, const Vec4& thrust_N, const Eigen::Vector3d& w_B, double roll_rad = 0.0,
                    double pitch_rad = 0.0);

// Mix with saturation: thrusts always in [0, T_max], and exactly
// MixUnclamped(U) whenever that fits. When it does not, the allocation is by
// rotor pair (1-3 and 2-4) with priorities roll/pitch > collective > yaw:
// yaw is given up first, so that a saturated rotor does not cap total thrust
// while the other pair has room (see rotor.cpp).
Vec4 Mix(const RotorSetModel& m, const Vec4& U);

}  // namespace raven::vehicles
