// Robustness modifications shared by the adaptive laws: dead-zone (3.19),
// projection operator (3.20)-(3.21) with its discrete-time guard, and the
// f(Lambda_hat) term (4.37).
// Internal: included by controllers/*.cpp and tests only.
#pragma once

#include <cmath>

#include <Eigen/Dense>

namespace raven::control::internal {

// (3.19), element-wise: 0 inside [-dz, dz], shifted towards 0 outside.
inline double DeadZone(double e, double dz) {
  if (e > dz) return e - dz;
  if (e < -dz) return e + dz;
  return 0.0;
}

// Convex f of (3.21): (||theta||^2 - theta_max^2) / (eps theta_max^2).
inline double ProjectionF(double norm2, double theta_max, double eps) {
  const double t2 = theta_max * theta_max;
  return (norm2 - t2) / (eps * t2);
}

// Proj(theta, v) of (3.20) for the update direction v (theta_dot = v):
// where f > 0 and v points outward (v^T grad f > 0) the outward component is
// scaled by (1 - f), so ||theta|| <= theta_max sqrt(1 + eps) in continuous time.
// grad f = 2 theta / (eps theta_max^2), so grad f grad f^T / ||grad f||^2 = theta theta^T / ||theta||^2.
template <typename Theta, typename V>
inline void ProjectColumn(const Theta& theta, V&& v, double theta_max, double eps) {
  const double norm2 = theta.squaredNorm();
  const double f = ProjectionF(norm2, theta_max, eps);
  if (f <= 0.0 || norm2 <= 0.0) return;
  const double outward = theta.dot(v);
  if (outward <= 0.0) return;
  v -= theta * (outward * f / norm2);
}

// Discrete-time guard for (3.20)-(3.22), applied to a column after its
// forward-Euler step: if ||theta|| > theta_max sqrt(1 + eps) (the f = 1 level set,
// the outer bound (3.20) guarantees in continuous time) the column is scaled back
// onto that ball. Radial scaling is the Euclidean projection onto the ball, a
// convex set, so the projected estimate is never farther (Euclidean) from any
// point of the ball, theta* included, than the unprojected one. Inside the ball
// nothing is touched (a read only), so laws that never reach the bound are
// bit-identical to the plain (3.20) Euler step. Why it is needed: (3.20) only
// scales the outward rate by (1 - f), so a finite step dT with a large gain
// crosses the ball; at the next step f >> 1 and (1 - f) turns the outward rate
// into an inward one f times larger, which crosses the origin to the far side,
// and so on, growing geometrically (theta_hat = -1.48e9 seen on the quadrotor,
// issue 14). With this guard f <= 1 at the start of every step, so (1 - f) is in
// [0, 1] and the inward rate is never amplified. Returns true if it scaled.
template <typename Theta>
inline bool ClampColumn(Theta&& theta, double theta_max, double eps) {
  const double bound = theta_max * std::sqrt(1.0 + eps);
  const double norm2 = theta.squaredNorm();
  if (!(norm2 > bound * bound)) return false;  // inside (or NaN: left for the fault checks)
  const double norm = std::isinf(norm2) ? theta.stableNorm() : std::sqrt(norm2);
  theta *= bound / norm;
  return true;
}

// f(lambda) of (4.37): 1/lambda - 1/eps when lambda < eps, else 0.
inline double LambdaPush(double lambda, double eps) {
  return lambda < eps ? 1.0 / lambda - 1.0 / eps : 0.0;
}

}  // namespace raven::control::internal
