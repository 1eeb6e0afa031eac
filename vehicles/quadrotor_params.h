// Physical parameters of a "+" quadrotor: rotor 1 on +x, 2 on +y, 3 on -x,
// 4 on -y (thesis ch. 3 layout). Every number not in the thesis is documented
// in vehicles/README.md with its source or reasoning.
#pragma once

#include <string>

namespace raven::vehicles {

struct QuadrotorParams {
  std::string name = "draganflyer";
  double mass_kg = 0.50;                   // all-up mass with markers and battery [kg]
  double Ixx_kgm2 = 5.0e-3;                // roll inertia [kg m^2]
  double Iyy_kgm2 = 5.0e-3;                // pitch inertia [kg m^2]
  double Izz_kgm2 = 9.0e-3;                // yaw inertia [kg m^2]
  double arm_m = 0.23;                     // centre to rotor hub, L in (3.1) [m]
  double rotor_radius_m = 0.14;            // blade radius [m]
  double thrust_to_weight = 2.0;           // 4 T_max / (m g) [-]
  double drag_torque_ratio_m = 0.016;      // rotor drag torque / thrust, k_Q / k_T [m]
  double rotor_inertia_kgm2 = 6.0e-5;      // J_R in (3.1), one rotor about its axis [kg m^2]
  double motor_tau_s = 0.05;               // first-order motor lag time constant [s]
  double hover_rotor_speed_radps = 250.0;  // rotor speed at hover thrust [rad/s]
  double body_height_m = 0.08;             // height of the collision box [m]
  // The onboard stability augmentation (section 3.4: the ground controller
  // "augments an onboard rate feedback controller"): rate-gyro damping that
  // runs on the vehicle at the physics rate, without the loop delay.
  double onboard_rate_gain = 0.22;      // U2 -= k p, U3 -= k q [N per rad/s]
  double onboard_yaw_rate_gain = 0.02;  // U4 -= k_r r [N m per rad/s]
  // Onboard attitude stiffness about level, at the physics rate from the
  // vehicle's own attitude (no radio delay, no motion capture): U2 -= k phi,
  // U3 -= k theta. The ground loop's design model includes it
  // (vehicles/INNER_LOOPS.md). 3 N/rad: with the 40 ms ground loop it cuts
  // the 45% hover failure's pitch excursion from 28.6 to 20.9 deg; 6 N/rad
  // loses that loop (measured, INNER_LOOPS.md). 0: rate damping only.
  double onboard_attitude_gain = 3.0;  // [N per rad]

  // Derived quantities.
  double max_thrust_N(double g) const { return thrust_to_weight * mass_kg * g / 4.0; }
  // k_T in T = k_T Omega^2, fixed by the hover speed [N s^2].
  double thrust_coeff(double g) const {
    return mass_kg * g / 4.0 / (hover_rotor_speed_radps * hover_rotor_speed_radps);
  }
  // Half the tip-to-tip span: the collision box's half side [m].
  double half_span_m() const { return arm_m + rotor_radius_m; }
};

// Built-in parameter sets: "draganflyer" (simulation default, T/W 2.0) and
// "draganflyer_flight" (T/W 1.33, the flight vehicle of ch. 5). Throws
// std::invalid_argument for an unknown name.
QuadrotorParams BuiltinParams(const std::string& name);
// Names accepted by BuiltinParams.
const char* BuiltinParamNames();

// Empty string if valid, else "field: reason" for the first bad field.
// The most thrust a rotor may make [N]: the watchdog's bound on rotor
// thrust and commands (worlds/sim/watchdog.h), and the loader's limit on a
// vehicle's thrust_to_weight x mass x gravity / 4 (a tonne-class quadrotor
// with thrust_to_weight 2 under Earth's gravity makes about 4900 N a rotor).
constexpr double kMaxRotorThrustN = 1e4;
std::string Validate(const QuadrotorParams& p);

}  // namespace raven::vehicles
