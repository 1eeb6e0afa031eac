#include "vehicles/relaxed_hover.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <Eigen/Dense>

namespace raven::vehicles {

namespace {

struct Wrench6 {
  Eigen::Vector3d f, tau;
};

// The body-frame wrench of rotors in steady state and of the air at rest,
// as the simulation applies them (worlds/sim/rotors.cpp, ApplyWrench).
Wrench6 SteadyWrench(const RotorSetModel& m, const AeroCoefficients* aero, const Vec4& thrust_N, const Vec4& lambda,
                     const Eigen::Vector3d& w_B) {
  RotorSetState s = SteadyRotors(m, thrust_N);
  s.lambda = lambda;
  // Commanded what they make: no lag step, no spin-up torque.
  const RotorWrench rw = StepRotors(m, s.thrust_N, w_B, 1e-3, s);
  Wrench6 out{Eigen::Vector3d::Zero(), rw.tau_B};
  for (int i = 0; i < 4; ++i) {
    out.f += rw.f_B[i];
    out.tau += m.p_B[i].cross(rw.f_B[i]);
  }
  if (aero) {
    const AeroWrench a = Aerodynamics(m, *aero, s, Eigen::Vector3d::Zero(), w_B);
    out.f += a.f_B;
    out.tau += a.tau_B;
  }
  return out;
}

// The thrusts of the family: neighbours at f, the opposite rotor at rho f
// (0 when lost), lost rotors 0.
Vec4 FamilyThrust(const std::array<bool, 4>& lost, int opposite, double rho, double f) {
  Vec4 T;
  for (int i = 0; i < 4; ++i) T[i] = lost[i] ? 0.0 : (i == opposite ? rho * f : f);
  return T;
}

}  // namespace

Eigen::Vector3d AngularAcceleration(const RotorSetModel& m, const AeroCoefficients* aero, const Vec4& thrust_N,
                                    const Vec4& lambda, const Eigen::Vector3d& w_B) {
  const QuadrotorParams& p = m.params;
  const Eigen::Vector3d I(p.Ixx_kgm2, p.Iyy_kgm2, p.Izz_kgm2);
  const Wrench6 w = SteadyWrench(m, aero, thrust_N, lambda, w_B);
  // Euler's equations: I w' = tau - w x (I w).
  return (w.tau - w_B.cross(I.cwiseProduct(w_B))).cwiseQuotient(I);
}

Eigen::Vector3d BodyForce(const RotorSetModel& m, const AeroCoefficients* aero, const Vec4& thrust_N,
                          const Vec4& lambda, const Eigen::Vector3d& w_B) {
  return SteadyWrench(m, aero, thrust_N, lambda, w_B).f;
}

RelaxedHover SolveRelaxedHover(const RotorSetModel& m, const AeroCoefficients* aero, const std::array<bool, 4>& lost,
                               double rho, double max_tilt_rad) {
  RelaxedHover h;
  h.lost = lost;
  int n_lost = 0, k = -1;
  for (int i = 0; i < 4; ++i)
    if (lost[i]) ++n_lost, k = k < 0 ? i : k;
  const bool pair = n_lost == 2 && lost[(k + 2) % 4];
  if (!(n_lost == 1 || pair)) {
    h.why = n_lost == 0 ? "no rotor lost: the vehicle can hold its heading"
                        : "only one lost rotor or one lost opposite pair has a relaxed hover here";
    return h;
  }
  if (!aero) {
    h.why = "no aerodynamics (aero: off): nothing damps the spin, so it has no steady rate";
    return h;
  }
  const int opposite = (k + 2) % 4;
  h.rho = pair ? 0.0 : rho;
  if (!(h.rho >= 0.0 && h.rho <= 1.0)) {
    h.why = "rho must be in [0, 1]";
    return h;
  }
  const QuadrotorParams& P = m.params;
  // The equilibrium is solved with the thrust limit lifted (SteadyRotors
  // clamps to it), then checked against it.
  RotorSetModel free = m;
  free.max_thrust_N = 1e300;
  const double mg = P.mass_kg * m.g_mps2;
  const Vec4 ones = Vec4::Ones();

  // Unknowns x = (f, p, q, r); residuals: the angular acceleration and the
  // weight carried along n = +-w / |w| (the sign that makes the thrust's
  // component along it positive).
  auto residual = [&](const Eigen::Vector4d& x, double rho_now) {
    const Vec4 T = FamilyThrust(lost, opposite, rho_now, x[0]);
    const Eigen::Vector3d w = x.tail<3>();
    const Eigen::Vector3d a = AngularAcceleration(free, aero, T, ones, w);
    const Eigen::Vector3d F = BodyForce(free, aero, T, ones, w);
    Eigen::Vector3d n = w.norm() > 0 ? Eigen::Vector3d(w.normalized()) : Eigen::Vector3d::UnitZ();
    if (F.dot(n) < 0) n = -n;
    Eigen::Vector4d res;
    res << a, (F.dot(n) - mg) / P.mass_kg;
    return res;
  };
  // The two-rotor spin as the start, continued in rho from 0.
  const double r0 = TwoRotorSpinRate(m, *aero, (k + 1) % 2);
  if (!std::isfinite(r0)) {
    h.why = "the rotor drag cannot balance the neighbours' drag torque below 1000 rad/s";
    return h;
  }
  Eigen::Vector4d x(mg / 2.0, 0.0, 0.0, r0);
  const int stages = h.rho > 0 ? 20 : 1;
  double err = INFINITY;
  for (int st = 1; st <= stages; ++st) {
    const double rho_now = h.rho * st / stages;
    for (int it = 0; it < 60; ++it) {
      const Eigen::Vector4d r = residual(x, rho_now);
      err = r.norm();
      if (err < 1e-11) break;
      Eigen::Matrix4d J;
      for (int j = 0; j < 4; ++j) {
        const double d = 1e-7 * std::max(1.0, std::abs(x[j]));
        Eigen::Vector4d xp = x, xm = x;
        xp[j] += d;
        xm[j] -= d;
        J.col(j) = (residual(xp, rho_now) - residual(xm, rho_now)) / (2 * d);
      }
      const Eigen::Vector4d dx = J.fullPivLu().solve(-r);
      double step = 1.0;  // damped: halve until the residual falls
      Eigen::Vector4d xn = x + dx;
      while (step > 1e-4 && !(residual(xn, rho_now).norm() < err)) {
        step *= 0.5;
        xn = x + step * dx;
      }
      x = xn;
      // A thrust would turn negative or the spin run away: no solution on this branch.
      if (!(x[0] > 0) || !(x.tail<3>().norm() < 1e4)) break;
    }
  }
  const Vec4 T = FamilyThrust(lost, opposite, h.rho, x[0]);
  h.thrust_N = T;
  h.w_B = x.tail<3>();
  const Eigen::Vector3d F = BodyForce(free, aero, T, ones, h.w_B);
  h.n_B = h.w_B.norm() > 0 ? Eigen::Vector3d(h.w_B.normalized()) : Eigen::Vector3d::UnitZ();
  if (F.dot(h.n_B) < 0) h.n_B = -h.n_B;
  h.tilt_rad = std::acos(std::clamp(h.n_B.z(), -1.0, 1.0));
  const double w2 = h.w_B.squaredNorm();
  h.orbit_radius_m = w2 > 0 ? (F - F.dot(h.n_B) * h.n_B).norm() / (P.mass_kg * w2) : 0.0;
  h.margin = 1.0 - T.maxCoeff() / m.max_thrust_N;
  h.residual = AngularAcceleration(free, aero, T, ones, h.w_B).norm();
  char buf[200];
  if (!(err < 1e-8) || !(x[0] > 0)) {
    std::snprintf(buf, sizeof buf, "no equilibrium found at rho %.3f (residual %.3g)", h.rho, err);
    h.why = buf;
  } else if (h.margin < 0) {
    std::snprintf(buf, sizeof buf, "needs %.3f N on a rotor, beyond T_max %.3f N", T.maxCoeff(), m.max_thrust_N);
    h.why = buf;
  } else if (h.tilt_rad > max_tilt_rad) {
    std::snprintf(buf, sizeof buf, "tilt %.1f deg beyond %.1f deg", h.tilt_rad * 180 / M_PI, max_tilt_rad * 180 / M_PI);
    h.why = buf;
  } else {
    h.feasible = true;
  }
  return h;
}

RelaxedHover BestRelaxedHover(const RotorSetModel& m, const AeroCoefficients* aero, const std::array<bool, 4>& lost,
                              double max_tilt_rad) {
  RelaxedHover best = SolveRelaxedHover(m, aero, lost, 0.0, max_tilt_rad);
  int n_lost = 0;
  for (bool l : lost) n_lost += l ? 1 : 0;
  if (n_lost != 1) return best;
  // The control authority is what the rotors have left: the feasible
  // solution whose busiest rotor is furthest from T_max.
  for (int j = 1; j <= 100; ++j) {
    const RelaxedHover h = SolveRelaxedHover(m, aero, lost, j / 100.0, max_tilt_rad);
    if (h.feasible && (!best.feasible || h.margin > best.margin)) best = h;
  }
  return best;
}

}  // namespace raven::vehicles
