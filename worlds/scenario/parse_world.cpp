// The world around the vehicles: the top-level numbers, the room, the
// rates, the sensor noise, the crash limits and the obstacles.
#include <limits>
#include <set>

#include "engine/delay_line.h"
#include "engine/schedule.h"

#include "worlds/scenario/internal/sections.h"

namespace raven::worlds::scenario_internal {

void ParseTopLevel(const Field& root, WorldSpec& w) {
  w.name = root["name"].string("");
  w.camera = root["camera"].string("");
  if (!w.camera.empty() && w.camera != "birdseye" && w.camera != "perspective" && w.camera.rfind("follow:", 0) != 0)
    root["camera"].fail("unknown camera '" + w.camera + "' (known: birdseye, perspective, follow:NAME)");
  w.dt_s = root["dt"].number(w.dt_s, 1e-5, 0.01, "s");
  // At most an hour of flight (a quadrotor battery lasts about 20 min): the
  // time series of a longer mission would be gigabytes.
  w.duration_s = root["duration"].number(w.duration_s, 0.0, 3600.0, "s");
  if (!(w.duration_s > 0.0)) root["duration"].fail("must be more than 0 s (a mission of no steps flies nothing)");
  // The range --seed takes (worlds/cli/internal/common.h, kMaxSeed).
  w.seed = static_cast<uint64_t>(root["seed"].integer(1, 0, std::numeric_limits<long long>::max()));
  w.physics.gravity_mps2 = root["gravity"].number(w.physics.gravity_mps2, 0.0, 100.0, "m/s^2");
  // A rotor's thrust is sized by the weight (thrust_to_weight x mass x
  // gravity): without gravity there is no thrust to fly with, and the hover
  // loops divide by it.
  if (!(w.physics.gravity_mps2 > 0.0))
    root["gravity"].fail("must be more than 0 m/s^2 (the rotors' thrust is thrust_to_weight x mass x gravity)");
  w.loop_delay.delay_s = root["delay"].number(w.loop_delay.delay_s, 0.0, 10.0, "s");
  if (root["delay"].present()) w.loop_delay.design_delay_where = root["delay"].where();
  if (engine::WholeSteps(w.loop_delay.delay_s, w.dt_s) < 0)
    root["delay"].fail("delay " + Num(w.loop_delay.delay_s) + " s is not a whole multiple of dt = " + Num(w.dt_s) +
                       " s");
  // The controller's design delay when it differs from the true one (raven margin).
  if (root["design_delay"].present()) {
    w.loop_delay.design_delay_s = root["design_delay"].number(0.0, 0.0, 10.0, "s");
    w.loop_delay.design_delay_where = root["design_delay"].where();
    if (engine::WholeSteps(w.loop_delay.design_delay_s, w.dt_s) < 0)
      root["design_delay"].fail("design_delay " + Num(w.loop_delay.design_delay_s) +
                                " s is not a whole multiple of dt = " + Num(w.dt_s) + " s");
  }
}

// dynamics: bullet | nonlinear | linear, and the actuators that go with it.
void ParseDynamics(const Field& root, WorldSpec& w) {
  const std::string d = root["dynamics"].string("bullet");
  try {
    w.physics.dynamics = vehicles::DynamicsFromName(d);
  } catch (const std::invalid_argument& e) {
    root["dynamics"].fail(e.what());
  }
  const Field a = root["actuators"];
  a.only_keys({"saturation", "motor_lag"});
  const bool thesis_linear = w.physics.dynamics == vehicles::Dynamics::Linear;
  w.physics.actuators.saturation = a["saturation"].boolean(!thesis_linear);
  w.physics.actuators.motor_lag = a["motor_lag"].boolean(!thesis_linear);
  // linear.frame: where (3.2)'s tilts act; read under every dynamics, so
  // that a sweep over dynamics can carry it, and used under linear only.
  const Field lin = root["linear"];
  lin.only_keys({"frame"});
  const std::string frame = lin["frame"].string("world");
  if (frame != "world" && frame != "heading")
    lin["frame"].fail("unknown frame '" + frame + "' (world: (3.2) as written, heading: the vehicle's heading)");
  w.physics.linear_heading_frame = frame == "heading";
}

void ParseRoom(const Field& room, RoomSpec& r) {
  room.only_keys({"size", "walls"});
  r.size_m = room["size"].vector(r.size_m, 3);
  for (int i = 0; i < 3; ++i)
    if (!(r.size_m[i] > 0)) room["size"].fail("every side must be > 0 m");
  for (int i = 0; i < 3; ++i)
    if (r.size_m[i] > kMaxRoomSide_m)
      room["size"].fail("every side must be at most " + Num(kMaxRoomSide_m) +
                        " m (the collision queries lose "
                        "their precision on obstacles far larger than the vehicles)");
  r.walls = room["walls"].boolean(r.walls);
}

void ParseRates(const Field& rates, double dt_s, RatesSpec& r) {
  rates.only_keys({"sensor", "controller", "log", "collision"});
  // Every rate divides the physics rate: a sensor or controller tick falls on a step.
  auto rate = [&](const char* key, double def) {
    const double hz = rates[key].positive(def, "Hz");
    if (engine::RateFromHz(hz, dt_s).period_steps < 0)
      rates[key].fail("rate " + Num(hz) + " Hz is not a whole divisor of the physics rate 1/dt = " + Num(1.0 / dt_s) +
                      " Hz");
    return hz;
  };
  r.sensor_hz = rate("sensor", r.sensor_hz);
  r.controller_hz = rate("controller", r.controller_hz);
  r.log_hz = rate("log", r.log_hz);
  r.collision_hz = rate("collision", r.collision_hz);
}

void ParseNoise(const Field& noise, vehicles::SensorNoise& n) {
  noise.only_keys({"position", "attitude", "velocity", "rate", "position_bias", "attitude_bias"});
  n.position.sigma = noise["position"].number(0.0, 0.0, 10.0, "m");
  n.attitude.sigma = noise["attitude"].number(0.0, 0.0, 1.0, "rad");
  n.velocity.sigma = noise["velocity"].number(0.0, 0.0, 10.0, "m/s");
  n.rate.sigma = noise["rate"].number(0.0, 0.0, 10.0, "rad/s");
  n.position.bias = noise["position_bias"].number(0.0, -10.0, 10.0, "m");
  n.attitude.bias = noise["attitude_bias"].number(0.0, -1.0, 1.0, "rad");
}

void ParseCrash(const Field& crash, CrashSpec& c) {
  crash.only_keys({"speed", "tilt"});
  c.speed_mps = crash["speed"].positive(c.speed_mps, "m/s");
  c.tilt_deg = crash["tilt"].number(c.tilt_deg, 1.0, 180.0, "deg");
}

void ParseObstacles(const Field& obstacles, std::vector<ObstacleSpec>& out) {
  obstacles.expect_sequence();
  // Each obstacle is a body every vehicle's collision queries test, every
  // step: a room of pillars and boxes, not a point cloud.
  constexpr size_t kMaxObstacles = 10000;
  if (obstacles.present() && obstacles.size() > kMaxObstacles)
    obstacles.fail(std::to_string(obstacles.size()) + " obstacles, more than the " + std::to_string(kMaxObstacles) +
                   " a scenario may have");
  std::set<std::string> names;
  for (size_t i = 0; obstacles.present() && i < obstacles.size(); ++i) {
    const Field o = obstacles.at(i);
    o.only_keys({"name", "type", "position", "radius", "height", "size"});
    ObstacleSpec s;
    s.type = o["type"].string(s.type);
    if (s.type != "pillar" && s.type != "box")
      o["type"].fail("unknown obstacle type '" + s.type + "' (known: pillar, box)");
    s.name = o["name"].string(s.type + std::to_string(i));
    if (const std::string bad = BadName(s.name); !bad.empty()) o["name"].fail("obstacle name " + bad);
    s.position_m = o["position"].vector(s.position_m, 3);
    s.radius_m = o["radius"].positive(s.radius_m, "m");
    s.height_m = o["height"].positive(s.height_m, "m");
    s.size_m = o["size"].vector(s.size_m, 3);
    for (int k = 0; k < 3; ++k)
      if (!(s.size_m[k] > 0)) o["size"].fail("every side must be > 0 m");
    if (!names.insert(s.name).second) o["name"].fail("duplicate obstacle name '" + s.name + "'");
    out.push_back(s);
  }
}

}  // namespace raven::worlds::scenario_internal
