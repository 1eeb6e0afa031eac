// Compile: the world built from a WorldSpec. The room and obstacles come
// first (in Bullet and FCL), then the vehicles with their rotors, sensors
// and inner loops, then the failure schedule and the formation.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>

#include "engine/format.h"
#include "worlds/sim/internal/vehicle.h"

namespace raven::worlds {
namespace {

// Seconds since t0 added to *acc (null: nothing; the clock is read anyway, it changes nothing built).
void AddSince(double* acc, std::chrono::steady_clock::time_point t0) {
  if (acc) *acc += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The longest design delay of the posicast-type laws, in controller steps
// (1 s at the flight tests' 100 Hz; the thesis designs on 40 ms).
constexpr int kMaxPosicastSteps = 100;

// The thesis's inner loop of vehicle `index`, designed for its rotors, the
// controller rate, the design delay and the sensor noise.
std::unique_ptr<const vehicles::InnerLoopModel> CompileLoop(const WorldSpec& spec, const VehicleSpec& vs,
                                                            const vehicles::RotorSetModel& model, size_t index,
                                                            SetupProfile* setup) {
  const vehicles::NoiseLevels nl{spec.noise.position.sigma, spec.noise.velocity.sigma, spec.noise.attitude.sigma,
                                 spec.noise.rate.sigma, 1.0 / spec.rates.sensor_hz};
  // The posicast-type laws (4.33) carry the last tau / dT inputs and
  // references in their regressor, so their adaptation gain Gamma grows with
  // the square of the design delay in controller steps (a 10 s
  // delay would take 1.1 GB and seconds to design). Past kMaxPosicastSteps the
  // design is refused before anything is allocated.
  const std::string& law = vs.controller.inner.law;
  if ((law == "apc" || law == "capc" || law == "tdr") && vs.controller.inner.known_delay) {
    const double steps = DesignDelay(spec) * spec.rates.controller_hz;
    if (steps > kMaxPosicastSteps + 1e-9) {
      const bool design = spec.loop_delay.design_delay_s >= 0.0;
      const std::string where =
          spec.loop_delay.design_delay_where.empty() ? spec.origin.source + ":1:1" : spec.loop_delay.design_delay_where;
      throw ScenarioError(where + ": error: " + (design ? "design_delay" : "delay") + ": " +
                          engine::Significant(DesignDelay(spec), 6) + " s is " + engine::Significant(steps, 6) +
                          " controller steps; vehicles." + std::to_string(index) + ".controller (" + law +
                          ") is designed on at most " + std::to_string(kMaxPosicastSteps) + " (" +
                          engine::Significant(kMaxPosicastSteps / spec.rates.controller_hz, 6) +
                          " s at rates.controller " + engine::Significant(spec.rates.controller_hz, 6) +
                          " Hz); a longer true delay can be flown with a shorter design_delay");
    }
  }
  try {
    vehicles::InnerLoopConfig cfg = vs.controller.inner;
    if (cfg.law == "ftc") {  // the law before the takeover, designed as that law (vehicles/ftc.h)
      cfg.law = cfg.ftc.before;
      cfg.ftc.enabled = true;
    }
    if (cfg.v_max < 0.0) cfg.v_max = CommandVelocityStep(spec, index);  // the gain rule's velocity case
    // (3.19) per component from the vehicle's own hover (section 3.5); the
    // baseline does not adapt and needs none.
    if (cfg.dead_zone == "measured" && cfg.law != "baseline" && cfg.dead_zone_noise.size() == 0) {
      const auto t0 = std::chrono::steady_clock::now();
      cfg.dead_zone_noise = HoverErrorNoise(spec, vs);
      AddSince(setup ? &setup->hover_noise_s : nullptr, t0);
    }
    const auto t0 = std::chrono::steady_clock::now();
    vehicles::InnerLoopModel compiled =
        vehicles::CompileInnerLoop(cfg, model, 1.0 / spec.rates.controller_hz, DesignDelay(spec), nl);
    compiled.heading_frame = spec.physics.tilts_in_heading_frame();
    auto loop = std::make_unique<const vehicles::InnerLoopModel>(std::move(compiled));
    if (setup) {
      AddSince(&setup->loops_s, t0);
      ++setup->loops;
    }
    return loop;
  } catch (const std::exception& e) {  // bad gains, or a design that has no solution (SolveCare)
    // A delay the law cannot be designed for is the delay key's error, not
    // the controller's: (4.33)'s tau must be whole controller steps.
    const std::string what = e.what();
    if (what.rfind("plant.tau", 0) == 0 && !spec.loop_delay.design_delay_where.empty()) {
      const bool design = spec.loop_delay.design_delay_s >= 0.0;
      throw ScenarioError(spec.loop_delay.design_delay_where + ": error: " + (design ? "design_delay" : "delay") +
                          ": " + engine::Significant(DesignDelay(spec), 6) +
                          " s is not a whole number of controller steps (" +
                          engine::Significant(1.0 / spec.rates.controller_hz, 6) + " s at rates.controller " +
                          engine::Significant(spec.rates.controller_hz, 6) + " Hz), which vehicles." +
                          std::to_string(index) + ".controller (" + vs.controller.inner.law + ") is designed on");
    }
    throw ScenarioError((vs.controller.where.empty() ? spec.origin.source + ":1:1" : vs.controller.where) +
                        ": error: vehicles." + std::to_string(index) + ".controller: " + e.what());
  }
}

// The inner loop's initial state: the start's offset from the command in the
// heading frame, its height, and its yaw unwrapped next to the commanded one.
vehicles::InnerLoopState StartLoop(const vehicles::InnerLoopModel& loop, const VehicleSpec& vs,
                                   const Eigen::Vector4d& cmd) {
  const double c = std::cos(vs.yaw_rad), sn = std::sin(vs.yaw_rad);
  const Eigen::Vector3d e0 = vs.position_m - cmd.head<3>();
  return vehicles::MakeInnerLoopState(
      loop, Eigen::Vector4d(c * e0.x() + sn * e0.y(), -sn * e0.x() + c * e0.y(), vs.position_m.z(),
                            cmd[3] + std::remainder(vs.yaw_rad - cmd[3], 2 * M_PI)));
}

}  // namespace

Simulation::Simulation(const WorldSpec& spec, SetupProfile* setup)
    : spec_(spec),
      world_(engine::WorldConfig{spec.dt_s, spec.physics.gravity_mps2}),
      sensor_rate_(engine::RateFromHz(spec.rates.sensor_hz, spec.dt_s)),
      controller_rate_(engine::RateFromHz(spec.rates.controller_hz, spec.dt_s)),
      log_rate_(engine::RateFromHz(spec.rates.log_hz, spec.dt_s)),
      collision_rate_(engine::RateFromHz(spec.rates.collision_hz, spec.dt_s)) {
  auto t0 = std::chrono::steady_clock::now();
  add_room();
  seps_.num_static = collision_.size();  // the room and obstacles come first
  bound_obstacles();
  AddSince(setup ? &setup->room_s : nullptr, t0);
  t0 = std::chrono::steady_clock::now();
  const int delay_steps = engine::WholeSteps(spec_.loop_delay.delay_s, spec_.dt_s);
  for (size_t i = 0; i < spec_.vehicles.size(); ++i) add_vehicle(static_cast<int>(i), delay_steps, setup);
  AddSince(setup ? &setup->vehicles_s : nullptr, t0);
  sq_error_sum_.assign(vehicles_.size(), 0.0);
  seps_.centres.resize(vehicles_.size());
  schedule_mission();
}

// A static body in both worlds; returns its collision id.
int Simulation::add_static(const std::string& name, const engine::ShapeSpec& shape, const Eigen::Vector3d& p,
                           int group) {
  engine::BodyDef d;
  d.name = name;
  d.shape = shape;
  d.p_WB = p;
  d.group = group;
  d.mask = 2;  // vehicles only: static pairs would be tested every step for nothing
  static_bodies_.push_back(world_.add_body(d));
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  if (shape.type != engine::ShapeType::kPlane) X.translation() = p;
  return collision_.add(name, shape, X);
}

// The room: floor, walls, obstacles, in both worlds.
// Collision groups: 1 floor and walls, 2 vehicles, 4 obstacles. With
// collision dynamics off, vehicles touch only the floor and walls.
void Simulation::add_room() {
  using engine::ShapeSpec;
  seps_.floor_id = add_static("floor", ShapeSpec::Plane(Eigen::Vector3d::UnitZ(), 0.0), Eigen::Vector3d::Zero(), 1);
  if (spec_.room.walls) {
    const double hx = spec_.room.size_m.x() / 2, hy = spec_.room.size_m.y() / 2;
    add_static("wall+x", ShapeSpec::Plane(-Eigen::Vector3d::UnitX(), -hx), Eigen::Vector3d::Zero(), 1);
    add_static("wall-x", ShapeSpec::Plane(Eigen::Vector3d::UnitX(), -hx), Eigen::Vector3d::Zero(), 1);
    add_static("wall+y", ShapeSpec::Plane(-Eigen::Vector3d::UnitY(), -hy), Eigen::Vector3d::Zero(), 1);
    add_static("wall-y", ShapeSpec::Plane(Eigen::Vector3d::UnitY(), -hy), Eigen::Vector3d::Zero(), 1);
  }
  for (const auto& o : spec_.obstacles) {
    if (o.type == "pillar")
      seps_.obstacle_ids.push_back(add_static(o.name, ShapeSpec::Cylinder(o.radius_m, o.height_m),
                                              o.position_m + Eigen::Vector3d(0, 0, o.height_m / 2), 4));
    else
      seps_.obstacle_ids.push_back(add_static(o.name, ShapeSpec::Box(o.size_m), o.position_m, 4));
  }
}

// Bounding volumes of the obstacles for the separation broad phase: a
// pillar's axis and radius, a box's centre and half diagonal. A vehicle is
// at least the distance from its centre to the segment, less both radii,
// from the obstacle.
void Simulation::bound_obstacles() {
  seps_.static_bounds.assign(seps_.num_static, StaticBound{});
  for (size_t k = 0; k < spec_.obstacles.size() && k < seps_.obstacle_ids.size(); ++k) {
    const ObstacleSpec& o = spec_.obstacles[k];
    StaticBound& b = seps_.static_bounds[seps_.obstacle_ids[k]];
    if (o.type == "pillar") {
      b.lo = o.position_m;
      b.hi = o.position_m + Eigen::Vector3d(0, 0, o.height_m);
      b.radius_m = o.radius_m;
    } else {
      b.lo = b.hi = o.position_m;
      b.radius_m = 0.5 * o.size_m.norm();
    }
  }
}

// Vehicle i: its body, collision shape, rotors at hover, first measurement
// and command, and its inner loop. Vehicles point into spec_ (this object's
// own copy), never into the constructor's argument.
void Simulation::add_vehicle(int i, int delay_steps, SetupProfile* setup) {
  const VehicleSpec& vs = spec_.vehicles[i];
  VehicleModel m;
  m.spec = &vs;
  m.rotors = vehicles::RotorSetModel::FromParams(vs.params, spec_.physics.gravity_mps2);
  m.rotors.saturation = spec_.physics.actuators.saturation;
  m.rotors.motor_lag = spec_.physics.actuators.motor_lag;
  for (int k = 0; k < 4; ++k) m.hub_offset_m = std::max(m.hub_offset_m, m.rotors.p_B[k].norm());
  m.dynamics = spec_.physics.dynamics;
  VehicleState s(vs, spec_, delay_steps, i);
  if (m.dynamics == vehicles::Dynamics::Bullet) {
    engine::BodyDef bd = vehicles::MakeBodyDef(vs.params, vs.name, vs.position_m, vs.yaw_rad);
    bd.group = 2;
    bd.mask = spec_.physics.collisions.dynamics ? -1 : 1;
    m.body = world_.add_body(bd);
  }
  s.modelled.body = vehicles::MakeModelState(vs.position_m, vs.yaw_rad);
  const engine::BodyState start =
      m.dynamics == vehicles::Dynamics::Bullet ? world_.state(m.body) : vehicles::ToBodyState(s.modelled.body);
  m.collision_id = collision_.add(vs.name, vehicles::CollisionShape(vs.params), internal::Pose(start));
  m.bound_radius_m = 0.5 * vehicles::CollisionShape(vs.params).size_m.norm();  // a box centred on the origin
  // Rotors start spinning at hover thrust, as a vehicle already in the air.
  s.rotors =
      vehicles::SteadyRotors(m.rotors, vehicles::Vec4::Constant(vs.params.mass_kg * spec_.physics.gravity_mps2 / 4));
  s.command_N = s.rotors.thrust_N;
  s.meas = vehicles::Measure(start, 0.0, spec_.noise, s.noise_rng);
  s.cmd = CommandAt(vs.controller, 0.0, &s.cmd_motion.v_W);
  if (vs.controller.type != "hover_pd") {
    m.loop = CompileLoop(spec_, vs, m.rotors, i, setup);
    s.loop = StartLoop(*m.loop, vs, s.cmd);
  }
  m.aero = spec_.air.aero.enabled;
  if (m.aero) m.aero_c = vehicles::ResolveAero(spec_.air.aero, vs.params, spec_.physics.gravity_mps2);
  if (spec_.air.wind.enabled) winds_.emplace_back(spec_.air.wind, spec_.dt_s, spec_.seed, i);
  VehicleMetrics metrics;
  metrics.name = vs.name;
  metrics_.push_back(metrics);
  vehicles_.push_back(std::make_unique<Vehicle>(std::move(m), std::move(s), world_));
}

// The failure schedule (phase failures wait until their vehicle's phase
// crosses theta_fail) and the formation's initial state.
void Simulation::schedule_mission() {
  failures_ = vehicles::MakeFailureSchedule(spec_.failures);
  last_phase_.assign(vehicles_.size(), NAN);
  swarm_.enabled = spec_.formation.enabled;
  if (!spec_.failures.empty()) swarm_.failed_vehicle = spec_.failures.front().vehicle;
  if (spec_.formation.enabled) {
    spec_.formation.circle.validate();
    formation_.circle = formation::MakeCircleState(spec_.formation.circle, 0.0);
    if (spec_.mission.manager.policy != formation::MissionPolicy::kNone)
      formation_.mission = formation::MakeMissionState(spec_.mission.manager, spec_.formation.circle);
    formation_.comm_limited = !formation::IsAllToAll(spec_.formation.comm);
    if (formation_.comm_limited) {
      formation_.comm = formation::MakeCommState(spec_.formation.circle, spec_.formation.comm, 0.0);
      formation_.comm_rng.seed(engine::StreamSeed(spec_.seed, "comm_drop"));
      formation_.comm_heard_sum.assign(vehicles_.size(), 0.0);
      formation_.comm_max_age_s.assign(vehicles_.size(), 0.0);
    }
  }
}

}  // namespace raven::worlds
