// Crashes: a vehicle's flight ends when it hits something faster than the
// crash speed or tilts beyond the crash angle; its motors go off and its
// body stays in the world.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "worlds/sim/internal/vehicle.h"

namespace raven::worlds {
namespace {

// "hit <what> at <speed> m/s" for the first contact of `body` faster than
// speed_mps, or "".
std::string ContactCause(const engine::PhysicsWorld& world, engine::BodyHandle body, double speed_mps) {
  for (const auto& c : world.contacts()) {
    if (!(c.a == body) && !(c.b == body)) continue;
    if (c.approach_speed_mps > speed_mps) {
      const engine::BodyHandle other = (c.a == body) ? c.b : c.a;
      char buf[160];
      std::snprintf(buf, sizeof buf, "hit %s at %.2f m/s", world.name(other).c_str(), c.approach_speed_mps);
      return buf;
    }
  }
  return "";
}

// "tilt <angle> deg beyond <limit> deg" if the body's z axis is tilted
// beyond limit_deg from the vertical, or "".
std::string TiltCause(const engine::BodyState& s, double limit_deg) {
  const double tilt_limit = limit_deg * M_PI / 180.0;
  const double tilt = std::acos(std::clamp((s.q_WB * Eigen::Vector3d::UnitZ()).z(), -1.0, 1.0));
  if (!(tilt > tilt_limit)) return "";  // NaN too: the watchdog, not a crash, reports it
  char buf[96];
  std::snprintf(buf, sizeof buf, "tilt %.1f deg beyond %.1f deg", tilt * 180 / M_PI, limit_deg);
  return buf;
}

}  // namespace

void Simulation::check_crashes() {
  const double t = time_s();
  for (size_t i = 0; i < vehicles_.size(); ++i) {
    Vehicle& v = *vehicles_[i];
    if (v.state.crashed) continue;
    std::string cause = ContactCause(world_, v.model.body, spec_.crash.speed_mps);
    if (cause.empty()) cause = TiltCause(world_.state(v.model.body), spec_.crash.tilt_deg);
    if (cause.empty()) continue;
    v.state.crashed = true;  // the flight ends: motors off, the body stays in the world
    v.state.command_N.setZero();
    metrics_[i].crashed = true;
    metrics_[i].crash_time_s = t;
    events_.push_back(Event{t, v.model.spec->name, "crash", cause});
  }
}

}  // namespace raven::worlds
