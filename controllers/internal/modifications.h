// Robustness modifications shared by the adaptive laws: dead-zone (3.19),
// projection operator (3.20)-(3.21), and the f(Lambda_hat) term (4.37).
// Internal: included by controllers/*.cpp and tests only.
#pragma once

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

// f(lambda) of (4.37): 1/lambda - 1/eps when lambda < eps, else 0.
inline double LambdaPush(double lambda, double eps) {
  return lambda < eps ? 1.0 / lambda - 1.0 / eps : 0.0;
}

}  // namespace raven::control::internal
