#include "vehicles/dynamics.h"

#include <cctype>
#include <cmath>
#include <stdexcept>

namespace raven::vehicles {

const char* DynamicsName(Dynamics d) {
  switch (d) {
    case Dynamics::Bullet:
      return "bullet";
    case Dynamics::Nonlinear:
      return "nonlinear";
    case Dynamics::Linear:
      return "linear";
  }
  return "?";
}

Dynamics DynamicsFromName(const std::string& name) {
  for (Dynamics d : {Dynamics::Bullet, Dynamics::Nonlinear, Dynamics::Linear})
    if (name == DynamicsName(d)) return d;
  throw std::invalid_argument("unknown dynamics '" + name + "' (bullet, nonlinear, linear)");
}

ModelState MakeModelState(const Eigen::Vector3d& p_W, double yaw_rad) {
  ModelState s;
  s.p_W = p_W;
  s.rpy.z() = yaw_rad;
  return s;
}

engine::BodyState ToBodyState(const ModelState& s) {
  const double phi = s.rpy.x(), theta = s.rpy.y(), psi = s.rpy.z();
  engine::BodyState b;
  b.p_WB = s.p_W;
  b.v_WB_W = s.v_W;
  b.q_WB = Eigen::Quaterniond(Eigen::AngleAxisd(psi, Eigen::Vector3d::UnitZ()) *
                              Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitY()) *
                              Eigen::AngleAxisd(phi, Eigen::Vector3d::UnitX()));
  const double sp = std::sin(phi), cp = std::cos(phi), st = std::sin(theta), ct = std::cos(theta);
  const Eigen::Vector3d& e = s.rpy_dot;
  const Eigen::Vector3d w_B(e.x() - st * e.z(), cp * e.y() + sp * ct * e.z(), -sp * e.y() + cp * ct * e.z());
  b.w_WB_W = b.q_WB * w_B;
  return b;
}

BodyWrench Resultant(const RotorSetModel& m, const RotorWrench& w, bool full) {
  BodyWrench r;
  const double c = m.params.drag_torque_ratio_m;
  for (int i = 0; i < 4; ++i) {
    r.thrust_N += w.f_B[i].z();
    r.tau_B += m.p_B[i].cross(w.f_B[i]);
    if (!full) r.tau_B.z() -= m.spin[i] * c * w.f_B[i].z();  // drag torque alone (rotor.cpp's sign)
  }
  if (full) r.tau_B += w.tau_B;  // drag, spin-up and gyroscopic
  return r;
}

namespace {

// d/dt of (p, v, rpy, rpy_dot) under (3.1).
struct Deriv {
  Eigen::Vector3d p, v, a, e;
};

Deriv Rates31(const QuadrotorParams& p, double g, const BodyWrench& w, const Eigen::Vector3d& f_W,
              const ModelState& s) {
  const double phi = s.rpy.x(), theta = s.rpy.y(), psi = s.rpy.z();
  const double cp = std::cos(phi), sp = std::sin(phi), ct = std::cos(theta), st = std::sin(theta);
  const double cs = std::cos(psi), ss = std::sin(psi);
  const double U1m = w.thrust_N / p.mass_kg;
  const Eigen::Vector3d& e = s.rpy_dot;
  const double Ix = p.Ixx_kgm2, Iy = p.Iyy_kgm2, Iz = p.Izz_kgm2;
  Deriv d;
  d.p = s.v_W;
  d.v = Eigen::Vector3d((cp * st * cs + sp * ss) * U1m, (cp * st * ss - sp * cs) * U1m, -g + cp * ct * U1m) +
        f_W / p.mass_kg;
  d.a = e;
  d.e = Eigen::Vector3d(e.y() * e.z() * (Iy - Iz) / Ix + w.tau_B.x() / Ix,
                        e.x() * e.z() * (Iz - Ix) / Iy + w.tau_B.y() / Iy,
                        e.x() * e.y() * (Ix - Iy) / Iz + w.tau_B.z() / Iz);
  return d;
}

ModelState Advance(const ModelState& s, const Deriv& d, double h) {
  ModelState r = s;
  r.p_W += h * d.p;
  r.v_W += h * d.v;
  r.rpy += h * d.a;
  r.rpy_dot += h * d.e;
  return r;
}

}  // namespace

void StepNonlinear(const QuadrotorParams& p, double g, const BodyWrench& w, const Eigen::Vector3d& f_W, double dt,
                   ModelState& s) {
  const Deriv k1 = Rates31(p, g, w, f_W, s);
  const Deriv k2 = Rates31(p, g, w, f_W, Advance(s, k1, 0.5 * dt));
  const Deriv k3 = Rates31(p, g, w, f_W, Advance(s, k2, 0.5 * dt));
  const Deriv k4 = Rates31(p, g, w, f_W, Advance(s, k3, dt));
  const double h = dt / 6.0;
  s.p_W += h * (k1.p + 2 * k2.p + 2 * k3.p + k4.p);
  s.v_W += h * (k1.v + 2 * k2.v + 2 * k3.v + k4.v);
  s.rpy += h * (k1.a + 2 * k2.a + 2 * k3.a + k4.a);
  s.rpy_dot += h * (k1.e + 2 * k2.e + 2 * k3.e + k4.e);
}

void StepLinear(const QuadrotorParams& p, double g, const BodyWrench& w, const Eigen::Vector3d& f_W, double dt,
                ModelState& s, bool heading_frame) {
  // Angular accelerations (3.2), held over the step: each angle is a
  // quadratic in time, and x, y (driven by g theta, -g phi) quartics.
  const Eigen::Vector3d alpha(w.tau_B.x() / p.Ixx_kgm2, w.tau_B.y() / p.Iyy_kgm2, w.tau_B.z() / p.Izz_kgm2);
  const Eigen::Vector3d a0 = f_W / p.mass_kg + Eigen::Vector3d(0, 0, w.thrust_N / p.mass_kg - g);
  const double h2 = dt * dt / 2, h3 = h2 * dt / 3, h4 = h3 * dt / 4;
  // Thrust vectoring x_h'' = g theta(t), y_h'' = -g phi(t), theta(t) =
  // theta0 + q0 t + alpha t^2 / 2. (3.2) is written in the world frame: a
  // heading changes nothing but psi. With heading_frame the vectoring is in
  // the frame of the heading at the step's start (the inner loops then act
  // in the measured heading's frame too); at psi = 0 the two are the same.
  const double th0 = s.rpy.y(), q0 = s.rpy_dot.y(), ph0 = s.rpy.x(), p0 = s.rpy_dot.x();
  const Eigen::Vector2d dp_h(g * (th0 * h2 + q0 * h3 + alpha.y() * h4), -g * (ph0 * h2 + p0 * h3 + alpha.x() * h4));
  const Eigen::Vector2d dv_h(g * (th0 * dt + q0 * h2 + alpha.y() * h3), -g * (ph0 * dt + p0 * h2 + alpha.x() * h3));
  const double c = heading_frame ? std::cos(s.rpy.z()) : 1.0, sn = heading_frame ? std::sin(s.rpy.z()) : 0.0;
  const Eigen::Matrix2d R = (Eigen::Matrix2d() << c, -sn, sn, c).finished();
  s.p_W.head<2>() += s.v_W.head<2>() * dt + a0.head<2>() * h2 + R * dp_h;
  s.v_W.head<2>() += a0.head<2>() * dt + R * dv_h;
  s.p_W.z() += s.v_W.z() * dt + a0.z() * h2;
  s.v_W.z() += a0.z() * dt;
  s.rpy += s.rpy_dot * dt + alpha * h2;
  s.rpy_dot += alpha * dt;
}

double StopAtFloor(double half_height_m, ModelState& s) {
  if (!(s.p_W.z() < half_height_m)) return 0.0;
  const double impact = std::max(0.0, -s.v_W.z());
  s.p_W.z() = half_height_m;
  if (s.v_W.z() < 0) {
    s.v_W.setZero();  // it stays where it came down (friction)
    s.rpy_dot.setZero();
  }
  return impact;
}

}  // namespace raven::vehicles
