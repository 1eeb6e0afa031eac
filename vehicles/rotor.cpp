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
  m.p_B = {Eigen::Vector3d(L, 0, 0), Eigen::Vector3d(0, L, 0), Eigen::Vector3d(-L, 0, 0), Eigen::Vector3d(0, -L, 0)};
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

RotorWrench StepRotors(const RotorSetModel& m, const Vec4& thrust_cmd_N, const Eigen::Vector3d& w_B, double dt_s,
                       RotorSetState& s) {
  const double tau = m.params.motor_tau_s;
  // The exact first-order step's factor, 1 - exp(-dt/tau): the same for
  // every call of a run, so the last one is kept (per thread) and reused
  // when tau and dt are those it was computed for.
  thread_local double memo_tau = NAN, memo_dt = NAN, memo_alpha = 1.0;
  double alpha = 1.0;
  if (tau > 0 && m.motor_lag) {
    if (tau != memo_tau || dt_s != memo_dt) {
      memo_tau = tau;
      memo_dt = dt_s;
      memo_alpha = 1.0 - std::exp(-dt_s / tau);
    }
    alpha = memo_alpha;
  }
  RotorWrench w;
  double spin_momentum = 0.0;  // sum of signed rotor speeds, Omega_R of (3.1) [rad/s]
  double spinup_torque = 0.0;  // reaction of the rotors' angular acceleration [N m]
  const double c = m.params.drag_torque_ratio_m;
  const double JR = m.params.rotor_inertia_kgm2;
  double drag_torque = 0.0;
  for (int i = 0; i < 4; ++i) {
    const double cmd = m.saturation ? std::clamp(thrust_cmd_N[i], 0.0, m.max_thrust_N) : thrust_cmd_N[i];
    s.thrust_N[i] += alpha * (cmd - s.thrust_N[i]);
    const double speed = std::sqrt(std::max(0.0, s.thrust_N[i]) / m.thrust_coeff);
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
  return Vec4(U[0] / 4 - U[2] / 2 + y, U[0] / 4 + U[1] / 2 - y, U[0] / 4 + U[2] / 2 + y, U[0] / 4 - U[1] / 2 - y);
}

Vec4 OnboardDamping(const RotorSetModel& m, const Vec4& T, const Eigen::Vector3d& w_B, double roll_rad,
                    double pitch_rad) {
  const double k = m.params.onboard_rate_gain, kr = m.params.onboard_yaw_rate_gain;
  const double ka = m.params.onboard_attitude_gain;
  if (k == 0 && kr == 0 && ka == 0) return T;
  Vec4 U = Unmix(m, T);
  U[1] -= k * w_B.x() + ka * roll_rad;
  U[2] -= k * w_B.y() + ka * pitch_rad;
  U[3] -= kr * w_B.z();
  return Mix(m, U);
}

// Allocation by rotor pair, with priorities roll/pitch > collective > yaw.
//
// The "+" layout splits into the pitch pair (rotors 1 and 3, on +-x) and the
// roll pair (2 and 4, on +-y). Each pair carries a differential d (U3 = T3 -
// T1, U2 = T2 - T4) and a sum S, and yaw is the difference of the sums,
// U4 = c (S13 - S24). With T_i in [0, T_max] a pair whose differential is d
// can carry any sum in [|d|, 2 T_max - |d|], independently of the other pair.
// So, in order:
//   1. the differentials, each clamped to [-T_max, T_max] only if it alone
//      does not fit (attitude is what keeps the vehicle upright);
//   2. the collective S13 + S24 = U1, clamped to the sum of the two pairs'
//      ranges (lift is what keeps it in the air);
//   3. yaw: the collective is split between the pairs as close to the
//      requested S13 - S24 = U4 / c as the pair ranges allow.
// Yaw goes first because it is the one axis a vehicle can live without:
// holding yaw with one rotor at lambda of its thrust forces every rotor to
// the same effective thrust m g / 4, which needs T/W >= 1/lambda (5.0 for an
// 80% loss; see the project's physics notes); below that the vehicle can
// carry its weight only by letting the drag torques go unbalanced, and spin. The previous mixer shifted the
// collective uniformly per rotor, so once one rotor hit T_max total thrust
// could not rise although the other pair had room; here the collective
// moves to whichever pair has room, at the cost of yaw.
//
// When MixUnclamped(U) fits in [0, T_max] every step above is exact, and it
// is returned as computed by MixUnclamped (bit for bit, so unsaturated
// flight is unchanged by this allocator).
Vec4 Mix(const RotorSetModel& m, const Vec4& U) {
  const double Tmax = m.max_thrust_N;
  const Vec4 exact = MixUnclamped(m, U);
  if (!m.saturation || (exact.minCoeff() >= 0.0 && exact.maxCoeff() <= Tmax)) return exact;
  const double c = m.params.drag_torque_ratio_m;
  // 1. Differentials.
  const double d13 = std::clamp(U[2], -Tmax, Tmax);  // T3 - T1
  const double d24 = std::clamp(U[1], -Tmax, Tmax);  // T2 - T4
  const double lo13 = std::abs(d13), hi13 = 2.0 * Tmax - lo13;
  const double lo24 = std::abs(d24), hi24 = 2.0 * Tmax - lo24;
  // 2. Collective.
  const double S = std::clamp(U[0], lo13 + lo24, hi13 + hi24);
  // 3. Yaw: S13 as near (S + U4/c) / 2 as both pairs' ranges allow
  //    (S24 = S - S13 in [lo24, hi24]). The interval is not empty since S
  //    lies in [lo13 + lo24, hi13 + hi24] (max then min, not std::clamp, so
  //    that a rounding-level inversion of its ends is harmless).
  const double D = c > 0 ? U[3] / c : 0.0;  // requested S13 - S24
  const double S13 = std::min(std::max(0.5 * (S + D), std::max(lo13, S - hi24)), std::min(hi13, S - lo24));
  const double S24 = S - S13;
  const Vec4 T(0.5 * (S13 - d13), 0.5 * (S24 + d24), 0.5 * (S13 + d13), 0.5 * (S24 - d24));
  return T.cwiseMax(0.0).cwiseMin(Tmax);  // rounding only
}

}  // namespace raven::vehicles
