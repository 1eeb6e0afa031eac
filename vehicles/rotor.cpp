#include "vehicles/rotor.h"

#include <algorithm>
#include <cmath>

namespace raven::vehicles {

RotorSetModel RotorSetModel::FromParams(const QuadrotorParams& p, double g_mps2) {
  RotorSetModel m;
  m.params = p;
  m.g_mps2 = g_mps2;
  m.max_thrust_N = p.max_thrust_N(g_mps2);
  m.thrust_coeff = p.thrust_coeff(g_mps2);
  const double L = p.arm_m;
  m.p_B = {Eigen::Vector3d(L, 0, 0), Eigen::Vector3d(0, L, 0), Eigen::Vector3d(-L, 0, 0),
           Eigen::Vector3d(0, -L, 0)};
  // The +-x pair spins clockwise, the +-y pair counter-clockwise, so that a
  // clockwise rotor's reaction torque is +z: U4 = c (T1 + T3 - T2 - T4).
  m.spin = {-1.0, 1.0, -1.0, 1.0};
  return m;
}

RotorSetState SteadyRotors(const RotorSetModel& m, const Vec4& thrust_N) {
  RotorSetState s;
  s.thrust_N = thrust_N.cwiseMax(0.0).cwiseMin(m.max_thrust_N);
  s.speed_radps = (s.thrust_N / m.thrust_coeff).cwiseSqrt();
  return s;
}

RotorWrench StepRotors(const RotorSetModel& m, const Vec4& thrust_cmd_N, const Eigen::Vector3d& w_B,
                       double dt_s, RotorSetState& s) {
  const double tau = m.params.motor_tau_s;
  const double alpha = tau > 0 ? 1.0 - std::exp(-dt_s / tau) : 1.0;  // exact first-order step
  RotorWrench w;
  double spin_momentum = 0.0;  // sum of signed rotor speeds, Omega_R of (3.1) [rad/s]
  double spinup_torque = 0.0;  // reaction of the rotors' angular acceleration [N m]
  const double c = m.params.drag_torque_ratio_m;
  const double JR = m.params.rotor_inertia_kgm2;
  double drag_torque = 0.0;
  for (int i = 0; i < 4; ++i) {
    const double cmd = std::clamp(thrust_cmd_N[i], 0.0, m.max_thrust_N);
    s.thrust_N[i] += alpha * (cmd - s.thrust_N[i]);
    const double speed = std::sqrt(s.thrust_N[i] / m.thrust_coeff);
    spinup_torque -= m.spin[i] * JR * (speed - s.speed_radps[i]) / dt_s;
    s.speed_radps[i] = speed;
    spin_momentum += m.spin[i] * speed;
    const double T = s.lambda[i] * s.wake[i] * s.thrust_N[i];
    w.f_B[i] = Eigen::Vector3d(0, 0, T);
    drag_torque -= m.spin[i] * c * T;  // reaction opposes the rotor's spin
  }
  // Gyroscopic torque of the rotors' angular momentum h = J_R Omega_R e_z:
  // tau = -w x h = -J_R Omega_R (q, -p, 0).
  const Eigen::Vector3d gyro = -JR * spin_momentum * Eigen::Vector3d(w_B.y(), -w_B.x(), 0.0);
  w.tau_B = gyro + Eigen::Vector3d(0, 0, drag_torque + spinup_torque);
  return w;
}

Vec4 Unmix(const RotorSetModel& m, const Vec4& T) {
  const double c = m.params.drag_torque_ratio_m;
  return Vec4(T.sum(), T[1] - T[3], T[2] - T[0], c * (T[0] + T[2] - T[1] - T[3]));
}

Vec4 MixUnclamped(const RotorSetModel& m, const Vec4& U) {
  const double c = m.params.drag_torque_ratio_m;
  const double y = c > 0 ? U[3] / (4.0 * c) : 0.0;
  return Vec4(U[0] / 4 - U[2] / 2 + y, U[0] / 4 + U[1] / 2 - y, U[0] / 4 + U[2] / 2 + y,
              U[0] / 4 - U[1] / 2 - y);
}

Vec4 OnboardDamping(const RotorSetModel& m, const Vec4& T, const Eigen::Vector3d& w_B) {
  const double k = m.params.onboard_rate_gain, kr = m.params.onboard_yaw_rate_gain;
  if (k == 0 && kr == 0) return T;
  Vec4 U = Unmix(m, T);
  U[1] -= k * w_B.x();
  U[2] -= k * w_B.y();
  U[3] -= kr * w_B.z();
  return Mix(m, U);
}

Vec4 Mix(const RotorSetModel& m, const Vec4& U) {
  const double Tmax = m.max_thrust_N;
  // Priorities: roll and pitch first, then collective, then yaw.
  // 1. Roll/pitch differential thrusts, scaled down only if their spread
  //    alone exceeds the thrust range.
  Vec4 A = MixUnclamped(m, Vec4(0.0, U[1], U[2], 0.0));
  const double spread = A.maxCoeff() - A.minCoeff();
  if (spread > Tmax) A *= Tmax / spread;
  // 2. Collective per rotor, shifted as little as needed to fit A.
  const double c = std::clamp(U[0] / 4.0, -A.minCoeff(), Tmax - A.maxCoeff());
  const Vec4 base = A + Vec4::Constant(c);
  // 3. As much yaw as fits: each rotor bounds the scale s in [0, 1].
  const Vec4 Y = MixUnclamped(m, Vec4(0.0, 0.0, 0.0, U[3]));
  double s = 1.0;
  for (int i = 0; i < 4; ++i) {
    if (Y[i] > 0) s = std::min(s, (Tmax - base[i]) / Y[i]);
    if (Y[i] < 0) s = std::min(s, -base[i] / Y[i]);
  }
  s = std::max(0.0, s);
  return (base + s * Y).cwiseMax(0.0).cwiseMin(Tmax);
}

}  // namespace raven::vehicles
