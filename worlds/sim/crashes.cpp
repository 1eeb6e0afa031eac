// Crashes: a vehicle's flight ends when it hits something faster than the
// crash speed or tilts beyond the crash angle; its motors go off and its
// body stays in the world.
//
// Down: a vehicle whose flight ended in a crash, or one that came down to
// the floor without crashing (a contact slower than crash.speed, e.g. motors
// too weak to hold it up) and stays there while its command asks it to fly.
// Once down, a vehicle stays down for the rest of the run. A vehicle that a
// fault-tolerant loop landed (motors off on the floor) is landed, not down.
//
// Left the room: a vehicle whose centre is outside the room's box (above
// its height, which no ceiling enforces, or past a wall's plane), once.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "worlds/sim/internal/vehicle.h"

namespace raven::worlds {

// The thresholds of "down" (resting on the floor under a flight command).
//
// kDownHeightM: the collision box's bottom (z - body_height/2) within this of
// the floor. A vehicle resting on the floor has its bottom at about 0 (the
// default world's failed vehicle rests at z = 0.04-0.07 m with a 0.08 m box:
// bottom at 0.00-0.03 m); 0.10 m leaves room for a tilted rest on an arm or
// a vehicle skidding along the floor, and is far below any flight altitude
// of the built-in worlds (0.5 m and up).
constexpr double kDownHeightM = 0.10;
// kDownHoldS: how long it must stay that low. A vehicle that touches or
// bounces off the floor and climbs away within a second is still flying;
// one that stays a full second while commanded above kDownCommandM is not.
// At the controller rate (100 Hz) this is 100 samples.
constexpr double kDownHoldS = 1.0;
// kDownCommandM: the position command must be above this for the rest to
// count. A vehicle that starts on the floor waiting for its climb command,
// or one commanded to land, is not down; 0.30 m is well above the box's
// half-height and below every flight altitude of the built-in worlds.
constexpr double kDownCommandM = 0.30;

namespace {

// "hit <what> at <speed> m/s" for contact c as seen from `body`.
std::string ContactCause(const engine::PhysicsWorld& world, const engine::Contact& c, engine::BodyHandle body) {
  const engine::BodyHandle other = (c.a == body) ? c.b : c.a;
  char buf[160];
  std::snprintf(buf, sizeof buf, "hit %s at %.2f m/s", world.name(other).c_str(), c.approach_speed_mps);
  return buf;
}

// "tilt <angle> deg beyond <limit> deg" if the body's z axis is tilted
// beyond limit_deg from the vertical, or "". cos_clear: a cosine above which
// the tilt is surely within the limit (NAN: none), so that the arc cosine is
// taken only near or beyond the limit.
std::string TiltCause(const engine::BodyState& s, double limit_deg, double cos_clear) {
  const double tilt_limit = limit_deg * M_PI / 180.0;
  const double z = (s.q_WB * Eigen::Vector3d::UnitZ()).z();
  if (z > cos_clear) return "";  // never true for NaN: the test below decides as before
  const double tilt = std::acos(std::clamp(z, -1.0, 1.0));
  if (!(tilt > tilt_limit)) return "";  // NaN too: the watchdog, not a crash, reports it
  char buf[96];
  std::snprintf(buf, sizeof buf, "tilt %.1f deg beyond %.1f deg", tilt * 180 / M_PI, limit_deg);
  return buf;
}

}  // namespace

void Simulation::check_crashes() {
  const double t = time_s();
  // Each body's first contact faster than the crash speed, in the order of
  // world_.contacts(): one pass over the contacts instead of one per vehicle.
  const std::vector<engine::Contact>& contacts = world_.contacts();
  if (!contacts.empty()) {
    first_fast_contact_.assign(world_.num_bodies(), -1);
    for (size_t k = 0; k < contacts.size(); ++k) {
      const engine::Contact& c = contacts[k];
      if (!(c.approach_speed_mps > spec_.crash.speed_mps)) continue;
      for (const engine::BodyHandle h : {c.a, c.b})
        if (h.valid() && h.id < world_.num_bodies() && first_fast_contact_[h.id] < 0)
          first_fast_contact_[h.id] = static_cast<int>(k);
    }
  }
  // cos(limit) with a margin far above the rounding of cos and acos: a body
  // whose z axis has a larger vertical component is within the limit, and
  // TiltCause returns "" for it without the arc cosine, as it would with it.
  const double tilt_limit = spec_.crash.tilt_deg * M_PI / 180.0;
  const double cos_clear = (tilt_limit >= 0.0 && tilt_limit < 3.0) ? std::cos(tilt_limit) + 1e-9 : NAN;
  for (size_t i = 0; i < vehicles_.size(); ++i) {
    Vehicle& v = *vehicles_[i];
    if (v.state.crashed) continue;
    std::string cause;
    if (v.model.dynamics == vehicles::Dynamics::Bullet) {
      const int id = v.model.body.id;
      if (!contacts.empty() && id >= 0 && id < static_cast<int>(first_fast_contact_.size()) &&
          first_fast_contact_[id] >= 0)
        cause = ContactCause(world_, contacts[first_fast_contact_[id]], v.model.body);
    } else if (v.state.modelled.floor_impact_mps > spec_.crash.speed_mps) {  // the models' floor (vehicles/dynamics.h)
      char buf[96];
      std::snprintf(buf, sizeof buf, "hit floor at %.2f m/s", v.state.modelled.floor_impact_mps);
      cause = buf;
    }
    if (cause.empty()) cause = TiltCause(v.body_state(), spec_.crash.tilt_deg, cos_clear);
    if (cause.empty()) continue;
    v.state.crashed = true;  // the flight ends: motors off, the body stays in the world
    v.state.command_N.setZero();
    metrics_[i].crashed = true;
    metrics_[i].crash_time_s = t;
    events_.push_back(Event{t, v.model.spec->name, "crash", cause});
  }
}

void Simulation::check_down() {
  const double t = time_s();
  for (size_t i = 0; i < vehicles_.size(); ++i) {
    Vehicle& v = *vehicles_[i];
    VehicleState& s = v.state;
    if (s.down) continue;
    double since = NAN;
    std::string detail;
    if (s.crashed) {
      since = metrics_[i].crash_time_s;
      for (auto it = events_.rbegin(); it != events_.rend(); ++it)
        if (it->kind == "crash" && it->vehicle == v.model.spec->name) {
          detail = "crashed: " + it->detail;
          break;
        }
    } else {
      const double z = v.body_state().p_WB.z();
      // A fault-tolerant loop that landed the vehicle (vehicles/ftc.h) was
      // commanded down by its own landing: landed, once, not down.
      if (s.loop.ftc_model && s.loop.ftc.landed) {
        if (!s.loop.ftc.landed_reported) {
          s.loop.ftc.landed_reported = true;
          char buf[96];
          std::snprintf(buf, sizeof buf, "landed at [%.2f, %.2f] m, motors off", v.body_state().p_WB.x(),
                        v.body_state().p_WB.y());
          events_.push_back(Event{t, v.model.spec->name, "landed", buf});
        }
        continue;
      }
      const bool low = z - 0.5 * v.model.spec->params.body_height_m < kDownHeightM && s.cmd.z() > kDownCommandM;
      if (!low) {
        s.low_since_s = NAN;
        continue;
      }
      if (std::isnan(s.low_since_s)) s.low_since_s = t;
      if (t - s.low_since_s < kDownHoldS - 0.5 * spec_.dt_s) continue;
      since = s.low_since_s;
      char buf[96];
      std::snprintf(buf, sizeof buf, "resting on the floor at z = %.3f m (command z = %.2f m) for %.1f s", z, s.cmd.z(),
                    kDownHoldS);
      detail = buf;
    }
    s.down = true;
    metrics_[i].down = true;
    metrics_[i].down_time_s = since;
    // The event at the moment it became down, in time order among the others.
    const auto at =
        std::upper_bound(events_.begin(), events_.end(), since, [](double x, const Event& e) { return x < e.t_s; });
    events_.insert(at, Event{since, v.model.spec->name, "down", detail});
  }
}

// The room (room.size, centred on the origin, from the floor up) has walls
// but no ceiling: a vehicle that climbs away, or passes a wall that is not
// there, flies on in empty space. The first step its centre is outside the
// room's box it has left the room: one "left_room" event, once per vehicle.
void Simulation::check_room() {
  const Eigen::Vector3d& size = spec_.room.size_m;
  const double hx = 0.5 * size.x(), hy = 0.5 * size.y(), top = size.z();
  for (size_t i = 0; i < vehicles_.size(); ++i) {
    if (metrics_[i].left_room) continue;
    const Vehicle& v = *vehicles_[i];
    const Eigen::Vector3d p = v.body_state().p_WB;
    const char* where = p.z() > top                                    ? "above the ceiling"
                        : std::abs(p.x()) > hx || std::abs(p.y()) > hy ? "past a wall"
                                                                       : nullptr;
    if (!where) continue;  // a NaN is the watchdog's, not a departure
    const double t = time_s();
    metrics_[i].left_room = true;
    metrics_[i].left_room_time_s = t;
    ++swarm_.vehicles_left_room;
    char buf[160];
    std::snprintf(buf, sizeof buf, "left the room %s at [%.2f, %.2f, %.2f] m (room %g x %g x %g m)", where, p.x(),
                  p.y(), p.z(), size.x(), size.y(), size.z());
    events_.push_back(Event{t, v.model.spec->name, "left_room", buf});
  }
}

}  // namespace raven::worlds
