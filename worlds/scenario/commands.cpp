// A controller's commands in time: where its steps put the command, and how
// fast the command moves.
#include <algorithm>
#include <cmath>

#include "worlds/scenario/scenario.h"

namespace raven::worlds {

Eigen::Vector4d CommandAt(const ControllerSpec& c, double t_s, Eigen::Vector2d* velocity_W) {
  Eigen::Vector4d cmd(c.target_m.x(), c.target_m.y(), c.target_m.z(), c.target_yaw_rad);
  Eigen::Vector2d v = Eigen::Vector2d::Zero();
  for (const CommandStep& st : c.commands) {
    if (st.time_s > t_s) break;
    Eigen::Vector4d to;
    to << st.position_m, st.yaw_rad;
    const bool ramping = st.ramp_s > 0 && t_s - st.time_s < st.ramp_s;
    const double frac = st.ramp_s > 0 ? std::min(1.0, (t_s - st.time_s) / st.ramp_s) : 1.0;
    // d/dt of cmd + frac (to - cmd): the ramp's rate while it runs (a later
    // step replaces the command, and with it the velocity).
    v = ramping ? Eigen::Vector2d((1.0 - frac) * v + (to - cmd).head<2>() / st.ramp_s)
                : Eigen::Vector2d((1.0 - frac) * v);
    cmd += frac * (to - cmd);
  }
  if (velocity_W) *velocity_W = v;
  return cmd;
}

double CommandVelocityStep(const WorldSpec& w, size_t vehicle) {
  const ControllerSpec& c = w.vehicles.at(vehicle).controller;
  // The velocity changes only where a step starts or a ramp ends: compare
  // it one controller step before each such time with at it.
  const double dT = 1.0 / w.rates.controller_hz;
  double step = 0.0;
  auto jump_at = [&](double t) {
    if (t <= 0.0 || t > w.duration_s) return;
    Eigen::Vector2d before, after;
    CommandAt(c, std::max(0.0, t - dT), &before);
    CommandAt(c, t, &after);
    step = std::max(step, (after - before).norm());
  };
  for (const CommandStep& st : c.commands) {
    jump_at(st.time_s);
    if (st.ramp_s > 0) jump_at(st.time_s + st.ramp_s);
  }
  // A formation steps its slots' velocity by up to omega r: from 0 at a
  // start without a ramp ((6.9) as written), and, under the configuration
  // controller, wherever (6.15)'s g switches (its sigmoid, alpha 50 per
  // rad^2, goes from 0 to 1 within a fraction of a second; the slot's
  // velocity is omega (1 - g) r). Either outer loop can fly a formation
  // world (compare's combinations), and the inner loop's gains must not
  // differ between the two, so every formation counts it.
  // With the bias's rate fed forward (bias_velocity), f's motion adds up to
  // r bias_rate_radps on top (f can start and stop moving within a step),
  // counted up to the scenarios' default bound 2 |omega|: a larger bound
  // (1e9, the law as written) has no step a loop could be designed for.
  if (w.formation.enabled) {
    const formation::CircleConfig& c = w.formation.circle;
    double slot = std::abs(c.omega_radps) * c.radius_m;
    if (c.bias_velocity) slot += std::min(c.bias_rate_radps, 2.0 * std::abs(c.omega_radps)) * c.radius_m;
    step = std::max(step, slot);
  }
  return step;
}

}  // namespace raven::worlds
