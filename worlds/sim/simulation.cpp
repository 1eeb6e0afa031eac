#include "worlds/sim/simulation.h"

#include <chrono>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>

#include <unistd.h>

#include "vehicles/quadrotor.h"

namespace raven::worlds {

struct Simulation::Vehicle {
  const VehicleSpec* spec;
  vehicles::RotorSetModel model;
  engine::BodyHandle body;
  int collision_id = -1;
  double bound_radius_m = 0.0;  // bounding sphere of the collision shape about the body origin [m]
  vehicles::RotorSetState rotors;
  vehicles::Measurement meas;
  vehicles::Vec4 command_N = vehicles::Vec4::Zero();  // latest controller output (rotor thrusts)
  vehicles::Vec4 applied_N = vehicles::Vec4::Zero();  // what reached the motors this step
  engine::DelayLine<vehicles::Vec4> delay;
  engine::RandomStream noise_rng;
  std::unique_ptr<vehicles::InnerLoopModel> loop;  // the thesis's inner loop (null: hover_pd)
  vehicles::InnerLoopState loop_state;
  Eigen::Vector4d cmd = Eigen::Vector4d::Zero();   // x, y, z [m], yaw [rad] now
  std::vector<TraceSample> trace;                  // at the controller rate
  bool crashed = false;
  bool failure_reported = false;
  bool fault_reported = false;
  Eigen::Vector3d injected_force_B = Eigen::Vector3d::Zero();  // inject_force(), for one step
  bool force_injected = false;

  Vehicle(const VehicleSpec& s, const WorldSpec& w, int delay_steps, int index)
      : spec(&s),
        model(vehicles::RotorSetModel::FromParams(s.params, w.gravity_mps2)),
        delay(delay_steps, vehicles::Vec4::Constant(s.params.mass_kg * w.gravity_mps2 / 4.0)),
        noise_rng(w.seed, "sensor_noise/" + std::to_string(index)) {}
};

namespace {

using Clock = std::chrono::steady_clock;
// Adds the time since *t0 to `acc` and restarts *t0 (profiling only).
inline void Lap(Clock::time_point* t0, double* acc) {
  const Clock::time_point t1 = Clock::now();
  *acc += std::chrono::duration<double>(t1 - *t0).count();
  *t0 = t1;
}

Eigen::Isometry3d Pose(const engine::BodyState& s) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = s.q_WB.toRotationMatrix();
  X.translation() = s.p_WB;
  return X;
}

}  // namespace

Eigen::Vector4d CommandAt(const ControllerSpec& c, double t_s) {
  Eigen::Vector4d cmd(c.target_m.x(), c.target_m.y(), c.target_m.z(), c.target_yaw_rad);
  for (const CommandStep& st : c.commands) {
    if (st.time_s > t_s) break;
    Eigen::Vector4d to;
    to << st.position_m, st.yaw_rad;
    const double frac = st.ramp_s > 0 ? std::min(1.0, (t_s - st.time_s) / st.ramp_s) : 1.0;
    cmd += frac * (to - cmd);
  }
  return cmd;
}

Simulation::Simulation(const WorldSpec& spec)
    : spec_(spec),
      world_(engine::WorldConfig{spec.dt_s, spec.gravity_mps2}),
      sensor_rate_(engine::RateFromHz(spec.rates.sensor_hz, spec.dt_s)),
      controller_rate_(engine::RateFromHz(spec.rates.controller_hz, spec.dt_s)),
      log_rate_(engine::RateFromHz(spec.rates.log_hz, spec.dt_s)),
      collision_rate_(engine::RateFromHz(spec.rates.collision_hz, spec.dt_s)) {
  // The room: floor, walls, obstacles, in both worlds.
  // Collision groups: 1 floor and walls, 2 vehicles, 4 obstacles. With
  // collision dynamics off, vehicles touch only the floor and walls.
  auto add_static = [&](const std::string& name, const engine::ShapeSpec& shape, const Eigen::Vector3d& p,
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
  };
  using engine::ShapeSpec;
  floor_id_ = add_static("floor", ShapeSpec::Plane(Eigen::Vector3d::UnitZ(), 0.0), Eigen::Vector3d::Zero(), 1);
  if (spec.room.walls) {
    const double hx = spec.room.size_m.x() / 2, hy = spec.room.size_m.y() / 2;
    add_static("wall+x", ShapeSpec::Plane(-Eigen::Vector3d::UnitX(), -hx), Eigen::Vector3d::Zero(), 1);
    add_static("wall-x", ShapeSpec::Plane(Eigen::Vector3d::UnitX(), -hx), Eigen::Vector3d::Zero(), 1);
    add_static("wall+y", ShapeSpec::Plane(-Eigen::Vector3d::UnitY(), -hy), Eigen::Vector3d::Zero(), 1);
    add_static("wall-y", ShapeSpec::Plane(Eigen::Vector3d::UnitY(), -hy), Eigen::Vector3d::Zero(), 1);
  }
  for (const auto& o : spec.obstacles) {
    if (o.type == "pillar")
      obstacle_ids_.push_back(add_static(o.name, ShapeSpec::Cylinder(o.radius_m, o.height_m),
                                         o.position_m + Eigen::Vector3d(0, 0, o.height_m / 2), 4));
    else
      obstacle_ids_.push_back(add_static(o.name, ShapeSpec::Box(o.size_m), o.position_m, 4));
  }

  num_static_ = collision_.size();  // the room and obstacles come first
  const int delay_steps = engine::WholeSteps(spec.delay_s, spec.dt_s);
  // Vehicles point into spec_ (this object's own copy), never into `spec`.
  for (size_t i = 0; i < spec_.vehicles.size(); ++i) {
    const VehicleSpec& vs = spec_.vehicles[i];
    auto v = std::make_unique<Vehicle>(vs, spec_, delay_steps, static_cast<int>(i));
    engine::BodyDef bd = vehicles::MakeBodyDef(vs.params, vs.name, vs.position_m, vs.yaw_rad);
    bd.group = 2;
    bd.mask = spec_.collisions.dynamics ? -1 : 1;
    v->body = world_.add_body(bd);
    v->collision_id = collision_.add(vs.name, vehicles::CollisionShape(vs.params), Pose(world_.state(v->body)));
    v->bound_radius_m = 0.5 * vehicles::CollisionShape(vs.params).size_m.norm();  // a box centred on the origin
    // Rotors start spinning at hover thrust, as a vehicle already in the air.
    v->rotors = vehicles::SteadyRotors(v->model, vehicles::Vec4::Constant(vs.params.mass_kg * spec.gravity_mps2 / 4));
    v->command_N = v->rotors.thrust_N;
    v->meas = vehicles::Measure(world_.state(v->body), 0.0, spec.noise, v->noise_rng);
    v->cmd = CommandAt(vs.controller, 0.0);
    if (vs.controller.type != "hover_pd") {
      const vehicles::NoiseLevels nl{spec.noise.position.sigma, spec.noise.velocity.sigma,
                                     spec.noise.attitude.sigma, spec.noise.rate.sigma};
      try {
        v->loop = std::make_unique<vehicles::InnerLoopModel>(vehicles::CompileInnerLoop(
            vs.controller.inner, v->model, 1.0 / spec.rates.controller_hz, DesignDelay(spec), nl));
      } catch (const std::exception& e) {  // bad gains, or a design that has no solution (solve_care)
        throw ScenarioError((vs.controller.where.empty() ? spec.source + ":1:1" : vs.controller.where) +
                            ": error: vehicles." + std::to_string(i) + ".controller: " + e.what());
      }
      const double c = std::cos(vs.yaw_rad), sn = std::sin(vs.yaw_rad);
      const Eigen::Vector3d e0 = vs.position_m - v->cmd.head<3>();
      v->loop_state = vehicles::MakeInnerLoopState(
          *v->loop, Eigen::Vector4d(c * e0.x() + sn * e0.y(), -sn * e0.x() + c * e0.y(), vs.position_m.z(),
                                    v->cmd[3] + std::remainder(vs.yaw_rad - v->cmd[3], 2 * M_PI)));
    }
    VehicleMetrics m;
    m.name = vs.name;
    metrics_.push_back(m);
    vehicles_.push_back(std::move(v));
  }
  sq_error_sum_.assign(vehicles_.size(), 0.0);

  // Failures at a formation phase wait, with an infinite onset time, until
  // their vehicle's phase crosses theta_fail.
  failures_ = spec_.failures;
  for (auto& f : failures_)
    if (!std::isnan(f.phase_rad)) f.time_s = INFINITY;
  last_phase_.assign(vehicles_.size(), NAN);
  swarm_.enabled = spec_.formation.enabled;
  if (!spec_.failures.empty()) swarm_.failed_vehicle = spec_.failures.front().vehicle;
  if (spec_.formation.enabled) {
    spec_.formation.circle.validate();
    circle_ = formation::MakeCircleState(spec_.formation.circle, 0.0);
  }
}

Simulation::~Simulation() = default;

double Simulation::time_s() const { return step_ * spec_.dt_s; }

void Simulation::sense_and_control() {
  const double t = time_s();
  Clock::time_point t0;
  if (profile_) t0 = Clock::now();
  if (sensor_rate_.due(step_))
    for (auto& v : vehicles_) v->meas = vehicles::Measure(world_.state(v->body), t, spec_.noise, v->noise_rng);
  if (profile_) Lap(&t0, &profile_->sensors_s);
  if (controller_rate_.due(step_)) {
    for (auto& v : vehicles_) v->cmd = CommandAt(v->spec->controller, t);
    outer_loop();
  }
  if (profile_) Lap(&t0, &profile_->outer_loop_s);
  for (auto& v : vehicles_) {
    if (controller_rate_.due(step_) && !v->crashed) {
      const vehicles::Vec4 U =
          v->loop ? vehicles::UpdateInnerLoop(*v->loop, v->loop_state, v->meas, v->cmd, t)
                  : vehicles::HoverPd(v->model, vehicles::HoverPdGains{}, v->meas, v->cmd.head<3>(), v->cmd[3]);
      if (profile_) {
        Lap(&t0, &profile_->inner_law_s);
        ++profile_->law_updates;
      }
      if (U.allFinite()) {
        v->command_N = vehicles::Mix(v->model, U);
      } else if (!v->fault_reported) {
        // A law that diverged must not poison the physics: the motors hold
        // the last finite command, and the fault is an event.
        v->fault_reported = true;
        events_.push_back(Event{t, v->spec->name, "controller_fault", "non-finite control output; holding the last command"});
      }
    }
    if (controller_rate_.due(step_)) {
      const engine::BodyState st = world_.state(v->body);
      TraceSample ts;
      ts.t = t;
      ts.p = st.p_WB;
      ts.rpy = vehicles::EulerZYX(st.q_WB);
      ts.cmd = v->cmd;
      ts.U = vehicles::Unmix(v->model, v->command_N);
      const double Tmax = v->model.max_thrust_N;
      ts.saturated = !v->crashed && (v->command_N.minCoeff() <= 1e-9 || v->command_N.maxCoeff() >= Tmax - 1e-9);
      ts.lambda = v->rotors.lambda;
      ts.lambda_hat = v->loop ? vehicles::CollectiveHealthEstimate(*v->loop, v->loop_state) : 1.0;
      v->trace.push_back(ts);
    }
    if (profile_) Lap(&t0, &profile_->mixer_trace_s);
  }
}

void Simulation::check_crashes() {
  const double t = time_s();
  const double tilt_limit = spec_.crash.tilt_deg * M_PI / 180.0;
  for (size_t i = 0; i < vehicles_.size(); ++i) {
    Vehicle& v = *vehicles_[i];
    if (v.crashed) continue;
    std::string cause;
    for (const auto& c : world_.contacts()) {
      if (!(c.a == v.body) && !(c.b == v.body)) continue;
      if (c.approach_speed_mps > spec_.crash.speed_mps) {
        const engine::BodyHandle other = (c.a == v.body) ? c.b : c.a;
        char buf[160];
        std::snprintf(buf, sizeof buf, "hit %s at %.2f m/s", world_.name(other).c_str(), c.approach_speed_mps);
        cause = buf;
        break;
      }
    }
    const engine::BodyState s = world_.state(v.body);
    const double tilt = std::acos(std::clamp((s.q_WB * Eigen::Vector3d::UnitZ()).z(), -1.0, 1.0));
    if (cause.empty() && tilt > tilt_limit) {
      char buf[96];
      std::snprintf(buf, sizeof buf, "tilt %.1f deg beyond %.1f deg", tilt * 180 / M_PI, spec_.crash.tilt_deg);
      cause = buf;
    }
    if (!cause.empty()) {
      v.crashed = true;  // the flight ends: motors off, the body stays in the world
      v.command_N.setZero();
      metrics_[i].crashed = true;
      metrics_[i].crash_time_s = t;
      events_.push_back(Event{t, v.spec->name, "crash", cause});
    }
  }
}

void Simulation::query_separations() {
  const size_t n = vehicles_.size();
  thread_local std::vector<Eigen::Vector3d> centre;
  centre.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Isometry3d X = Pose(world_.state(vehicles_[i]->body));
    collision_.set_pose(vehicles_[i]->collision_id, X);
    centre[i] = X.translation();
  }
  const double t = time_s();
  // Each vehicle's nearest object comes from the distances below (every
  // vehicle pair once, and every static object), so nothing is computed twice.
  auto nearest = [&](size_t i, int other, double d) {
    VehicleMetrics& m = metrics_[i];
    if (d < m.min_separation_m) {
      m.min_separation_m = d;
      m.nearest_object = collision_.name(other);
    }
  };
  auto contact = [&](size_t i, int other, bool is_vehicle, double d) {
    const int a = vehicles_[i]->collision_id;
    bool& was = touching_[{a, other}];
    const bool touching = d <= 0.0;
    if (touching && !was) {
      const std::string cls = collision_class(static_cast<int>(i), other);
      ++swarm_.collisions[cls];
      (is_vehicle ? swarm_.vehicle_collisions : swarm_.obstacle_collisions) += 1;
      events_.push_back(Event{t, vehicles_[i]->spec->name, "collision", cls + " (" + collision_.name(other) + ")"});
    }
    was = touching;
  };
  // Broad phase over the vehicle pairs: the distance between two vehicles is
  // at least the distance of their centres less their bounding spheres'
  // radii (`lb`). A pair whose bound is positive, that was not touching, and
  // whose bound is no smaller than every minimum its distance could lower
  // (d_min now, both vehicles' minima so far) cannot change any figure or
  // event, so its FCL distance is not computed: the results are exactly
  // those of the all-pairs loop, with O(N) FCL queries once the minima are
  // known instead of N(N-1)/2. The bound is a few flops per pair. kSlack
  // keeps FCL's own tolerance out of the comparison.
  constexpr double kSlack = 1e-3;  // [m]
  auto lower_bound = [&](size_t i, size_t j) {
    return (centre[i] - centre[j]).norm() - vehicles_[i]->bound_radius_m - vehicles_[j]->bound_radius_m - kSlack;
  };
  // d_min(t) starts from the pair with the smallest bound (an exact
  // distance, so an upper bound of the minimum that prunes from the start).
  d_min_now_ = INFINITY;
  {
    double best = INFINITY;
    size_t bi = 0, bj = 0;
    for (size_t i = 0; i < n; ++i)
      for (size_t j = i + 1; j < n; ++j) {
        const double lb = lower_bound(i, j);
        if (lb < best) best = lb, bi = i, bj = j;
      }
    if (std::isfinite(best)) d_min_now_ = collision_.distance(vehicles_[bi]->collision_id, vehicles_[bj]->collision_id);
  }
  // Bounding volumes of the obstacles, as a segment [lo, hi] swept by a
  // radius: a pillar's axis and radius, a box's centre and half diagonal
  // (radius 0: a plane, never pruned). A vehicle is at least the distance
  // from its centre to the segment, less both radii, from the obstacle.
  thread_local std::vector<Eigen::Vector3d> static_lo, static_hi;
  thread_local std::vector<double> static_radius;
  static_lo.assign(num_static_, Eigen::Vector3d::Zero());
  static_hi.assign(num_static_, Eigen::Vector3d::Zero());
  static_radius.assign(num_static_, 0.0);
  for (size_t k = 0; k < spec_.obstacles.size() && k < obstacle_ids_.size(); ++k) {
    const ObstacleSpec& o = spec_.obstacles[k];
    const int id = obstacle_ids_[k];
    if (o.type == "pillar") {
      static_lo[id] = o.position_m;
      static_hi[id] = o.position_m + Eigen::Vector3d(0, 0, o.height_m);
      static_radius[id] = o.radius_m;
    } else {
      static_lo[id] = static_hi[id] = o.position_m;
      static_radius[id] = 0.5 * o.size_m.norm();
    }
  }
  auto segment_distance = [](const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    const Eigen::Vector3d ab = b - a;
    const double len2 = ab.squaredNorm();
    const double u = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    return (p - (a + u * ab)).norm();
  };
  auto was_touching = [&](int a, int b) {
    const auto it = touching_.find({a, b});
    return it != touching_.end() && it->second;
  };
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = i + 1; j < n; ++j) {
      const double lb = lower_bound(i, j);
      const VehicleMetrics &mi = metrics_[i], &mj = metrics_[j];
      if (lb > 0.0 && lb >= d_min_now_ && lb >= mi.min_vehicle_separation_m && lb >= mj.min_vehicle_separation_m &&
          lb >= mi.min_separation_m && lb >= mj.min_separation_m &&
          !was_touching(vehicles_[i]->collision_id, vehicles_[j]->collision_id))
        continue;
      const double d = collision_.distance(vehicles_[i]->collision_id, vehicles_[j]->collision_id);
      d_min_now_ = std::min(d_min_now_, d);
      metrics_[i].min_vehicle_separation_m = std::min(metrics_[i].min_vehicle_separation_m, d);
      metrics_[j].min_vehicle_separation_m = std::min(metrics_[j].min_vehicle_separation_m, d);
      nearest(i, vehicles_[j]->collision_id, d);
      nearest(j, vehicles_[i]->collision_id, d);
      contact(i, vehicles_[j]->collision_id, true, d);
    }
    // Obstacles and walls (the floor is a landing, not a collision). An
    // obstacle's distance is pruned as a pair's is (walls and floor are
    // planes, answered analytically, and always computed).
    for (int o = 0; o < num_static_; ++o) {
      if (static_radius[o] > 0.0) {
        const double lb = segment_distance(centre[i], static_lo[o], static_hi[o]) - vehicles_[i]->bound_radius_m -
                          static_radius[o] - kSlack;
        if (lb > 0.0 && lb >= metrics_[i].min_separation_m && !was_touching(vehicles_[i]->collision_id, o)) continue;
      }
      const double d = collision_.distance(vehicles_[i]->collision_id, o);
      nearest(i, o, d);
      if (o != floor_id_) contact(i, o, false, d);
    }
  }
  if (d_min_now_ < swarm_.d_min_m) {
    swarm_.d_min_m = d_min_now_;
    swarm_.d_min_time_s = t;
  }
}

void Simulation::apply_injections() {
  const WorldSpec& w = spec_;
  if (w.inject.empty()) return;
  const long long now = std::llround(time_s() / w.dt_s);
  for (const InjectSpec& in : w.inject) {
    if (std::llround(in.time_s / w.dt_s) != now) continue;
    if (in.into == "force") {
      inject_force(in.vehicle, Eigen::Vector3d(0.0, 0.0, NAN));
    } else if (vehicles::InnerLoopState* s = mutable_inner_state(in.vehicle)) {
      // An adaptive parameter if the law has any, else the reference model.
      if (s->law.theta_hat.size() > 0) s->law.theta_hat(0, 0) = NAN;
      else if (s->law.x_m.size() > 0) s->law.x_m[0] = NAN;
      else s->u[0] = NAN;
    }
  }
}


std::optional<Fault> Simulation::check_state() const {
  const long long step = std::llround(time_s() / spec_.dt_s);
  for (int i = 0; i < num_vehicles(); ++i) {
    const engine::BodyState body = vehicle_state(i);
    const VehicleReading r{body, rotor_state(i), rotor_command(i), inner_state(i)};
    if (auto f = CheckVehicle(i, spec_.vehicles[i].name, r, time_s(), step)) return f;
  }
  return std::nullopt;
}

void Simulation::step() {
  if (fault_) return;      // the watchdog stopped this mission; its state is not physics any more
  apply_injections();      // the scenario's `inject` entries due now (a testing aid)
  sense_and_control();
  Clock::time_point t0;
  if (profile_) t0 = Clock::now();
  if (controller_rate_.due(step_)) trigger_phase_failures();
  if (profile_) Lap(&t0, &profile_->outer_loop_s);
  apply_propwash();
  if (profile_) Lap(&t0, &profile_->propwash_s);
  const double t = time_s();
  for (size_t i = 0; i < vehicles_.size(); ++i) {
    Vehicle& v = *vehicles_[i];
    const bool failed = vehicles::ApplyFailures(failures_, static_cast<int>(i), t, v.rotors);
    if (failed && !v.failure_reported) {
      v.failure_reported = true;
      if (static_cast<int>(i) == swarm_.failed_vehicle) swarm_.failure_time_s = t;
      char buf[96];
      std::snprintf(buf, sizeof buf, "effectiveness now [%.2f %.2f %.2f %.2f]", v.rotors.lambda[0],
                    v.rotors.lambda[1], v.rotors.lambda[2], v.rotors.lambda[3]);
      events_.push_back(Event{t, v.spec->name, "failure", buf});
    }
    // The controller's output reaches the motors `delay` later; a crashed
    // vehicle's motors are off at once.
    v.applied_N = v.delay.push(v.command_N);
    if (v.crashed) v.applied_N.setZero();
    const engine::BodyState s = world_.state(v.body);
    // The onboard rate damping acts on the delayed command, undelayed itself.
    if (!v.crashed) v.applied_N = vehicles::OnboardDamping(v.model, v.applied_N, s.w_WB_B());
    const vehicles::RotorWrench w = vehicles::StepRotors(v.model, v.applied_N, s.w_WB_B(), spec_.dt_s, v.rotors);
    vehicles::ApplyWrench(world_, v.body, w, v.model);
    if (v.force_injected) {
      world_.apply_force_B(v.body, v.injected_force_B, Eigen::Vector3d::Zero());
      v.force_injected = false;
    }
  }
  if (profile_) Lap(&t0, &profile_->rotors_s);
  world_.step();
  ++step_;
  if (profile_) Lap(&t0, &profile_->physics_s);
  // The watchdog: a non-finite or runaway state ends the mission at this step.
  if ((fault_ = check_state())) return;
  check_crashes();
  if (profile_) Lap(&t0, &profile_->crashes_s);
  if (collision_rate_.due(step_)) {
    query_separations();
    if (profile_) ++profile_->separation_queries;
  }
  if (profile_) Lap(&t0, &profile_->separations_s);
  for (size_t i = 0; i < vehicles_.size(); ++i) {
    const double e = (vehicles_[i]->cmd.head<3>() - world_.state(vehicles_[i]->body).p_WB).norm();
    metrics_[i].max_position_error_m = std::max(metrics_[i].max_position_error_m, e);
    sq_error_sum_[i] += e * e;
    if (swarm_.enabled) {
      swarm_.tracking_error += e * e * spec_.dt_s;
      if (static_cast<int>(i) == swarm_.failed_vehicle && vehicles_[i]->failure_reported)
        swarm_.departure_radius_m = std::max(swarm_.departure_radius_m, e);
    }
  }
  ++error_samples_;
  if (profile_) {
    Lap(&t0, &profile_->metrics_s);
    ++profile_->steps;
  }
}

void Simulation::outer_loop() {
  if (!spec_.formation.enabled) return;
  const FormationSpec& fs = spec_.formation;
  const double t = time_s();
  const double dt = 1.0 / spec_.rates.controller_hz;
  if (t < fs.start_s) return;  // hovering on the slots until the mission starts
  std::vector<Eigen::Vector3d> pos;
  for (const auto& v : vehicles_) pos.push_back(v->meas.p_W);
  circle_out_ = formation::Step(fs.circle, circle_, pos, t - fs.start_s, dt);
  for (size_t i = 0; i < vehicles_.size(); ++i) {
    const formation::Waypoint& w = circle_out_.waypoints[i];
    vehicles_[i]->cmd = Eigen::Vector4d(w.x_m, w.y_m, w.z_m, w.psi_rad);
  }
  // Table 6.2's formation error: integral of sum_i e_i,form^2.
  swarm_.formation_error += circle_out_.e_form.squaredNorm() * dt;
}

void Simulation::trigger_phase_failures() {
  const double t = time_s();
  for (size_t i = 0; i < vehicles_.size(); ++i) {
    const Eigen::Vector3d& p = vehicles_[i]->meas.p_W;
    const double phase = std::atan2(p.y(), p.x());
    for (auto& f : failures_) {
      if (f.vehicle != static_cast<int>(i) || std::isnan(f.phase_rad) || t < spec_.formation.start_s) continue;
      // Crossing theta_fail in the direction of motion (wrap-aware).
      const double before = std::isnan(last_phase_[i]) ? NAN : std::remainder(last_phase_[i] - f.phase_rad, 2 * M_PI);
      const double now = std::remainder(phase - f.phase_rad, 2 * M_PI);
      const double dir = spec_.formation.circle.omega_radps > 0 ? 1.0 : -1.0;
      if (!std::isnan(before) && dir * before < 0 && dir * now >= 0 && std::abs(now - before) < M_PI) {
        f.time_s = t;
        f.phase_rad = NAN;  // now an ordinary failure from t on
      }
    }
    last_phase_[i] = phase;
  }
}

void Simulation::apply_propwash() {
  if (!spec_.propwash.enabled || vehicles_.size() < 2) return;
  std::vector<vehicles::RotorDisk> disks;
  disks.reserve(4 * vehicles_.size());
  for (size_t i = 0; i < vehicles_.size(); ++i) {
    const Vehicle& v = *vehicles_[i];
    const engine::BodyState s = world_.state(v.body);
    const Eigen::Matrix3d R = s.q_WB.toRotationMatrix();
    const vehicles::Vec4 T = v.rotors.lambda.cwiseProduct(v.rotors.thrust_N);
    for (int k = 0; k < 4; ++k)
      disks.push_back(vehicles::RotorDisk{s.p_WB + R * v.model.p_B[k], R.col(2), T[k],
                                          v.model.params.rotor_radius_m, static_cast<int>(i)});
  }
  const std::vector<double> f = vehicles::ThrustFactors(spec_.propwash, disks);
  for (size_t i = 0; i < vehicles_.size(); ++i)
    for (int k = 0; k < 4; ++k) vehicles_[i]->rotors.wake[k] = f[4 * i + k];
}

std::string Simulation::collision_class(int a, int other_id) const {
  // Classes relative to the failed vehicle (ch. 6): its leading and trailing
  // neighbours in the direction of motion, the opposite ones, or an obstacle.
  const int failed = swarm_.failed_vehicle;
  std::string other;
  int other_vehicle = -1;
  for (size_t j = 0; j < vehicles_.size(); ++j)
    if (vehicles_[j]->collision_id == other_id) other_vehicle = static_cast<int>(j);
  if (other_vehicle < 0) {
    if (other_id == floor_id_) other = "floor";
    else if (std::find(obstacle_ids_.begin(), obstacle_ids_.end(), other_id) != obstacle_ids_.end()) other = "pillar";
    else other = "wall";
    return (failed < 0 || a == failed) ? other : "other-" + other;
  }
  if (failed < 0 || (a != failed && other_vehicle != failed)) return "other";
  const int n = static_cast<int>(vehicles_.size());
  const int b = (a == failed) ? other_vehicle : a;
  const int ahead = ((b - failed) % n + n) % n;  // slots ahead in the direction of motion
  const bool ccw = !spec_.formation.enabled || spec_.formation.circle.omega_radps > 0;
  if (2 * ahead == n) return "opposite";
  const bool leading = ccw ? (2 * ahead < n) : (2 * ahead > n);
  return leading ? "leading" : "trailing";
}

const vehicles::Vec4& Simulation::rotor_command(int i) const { return vehicles_.at(i)->command_N; }
void Simulation::inject_force(int i, const Eigen::Vector3d& f_B) {
  vehicles_.at(i)->injected_force_B = f_B;
  vehicles_.at(i)->force_injected = true;
}
vehicles::InnerLoopState* Simulation::mutable_inner_state(int i) {
  return vehicles_.at(i)->loop ? &vehicles_.at(i)->loop_state : nullptr;
}
engine::BodyState Simulation::vehicle_state(int i) const { return world_.state(vehicles_.at(i)->body); }
const vehicles::RotorSetState& Simulation::rotor_state(int i) const { return vehicles_.at(i)->rotors; }
const std::vector<TraceSample>& Simulation::trace(int i) const { return vehicles_.at(i)->trace; }
const vehicles::InnerLoopState* Simulation::inner_state(int i) const {
  return vehicles_.at(i)->loop ? &vehicles_.at(i)->loop_state : nullptr;
}
const vehicles::InnerLoopModel* Simulation::inner_model(int i) const { return vehicles_.at(i)->loop.get(); }
bool Simulation::crashed(int i) const { return vehicles_.at(i)->crashed; }
Eigen::Vector3d Simulation::command(int i) const { return vehicles_.at(i)->cmd.head<3>(); }
double Simulation::health_estimate(int i) const {
  const Vehicle& v = *vehicles_.at(i);
  return v.loop ? vehicles::CollectiveHealthEstimate(*v.loop, v.loop_state) : 1.0;
}
Eigen::Vector4d Simulation::control_input(int i) const {
  const Vehicle& v = *vehicles_.at(i);
  return vehicles::Unmix(v.model, v.command_N);
}

std::string Simulation::state_hash() const {
  engine::StateHasher h;
  for (const auto& v : vehicles_) {
    const engine::BodyState s = world_.state(v->body);
    h.add_all(s.p_WB);
    h.add_all(s.q_WB.coeffs());
    h.add_all(s.v_WB_W);
    h.add_all(s.w_WB_W);
    h.add_all(v->rotors.thrust_N);
  }
  return h.hex();
}

std::vector<std::string> Simulation::log_columns() const {
  std::vector<std::string> c{"t"};
  if (spec_.formation.enabled) {
    c.push_back("d_min");
    c.push_back("formation.g");
    c.push_back("formation.bias");
  }
  for (const auto& v : vehicles_) {
    const std::string n = v->spec->name + ".";
    for (const char* f : {"x", "y", "z", "roll", "pitch", "yaw", "vx", "vy", "vz", "p", "q", "r", "x_cmd", "y_cmd",
                          "z_cmd", "T1", "T2", "T3", "T4", "T1_cmd", "T2_cmd", "T3_cmd", "T4_cmd", "lambda1",
                          "lambda2", "lambda3", "lambda4", "lambda_hat", "U1", "U2", "U3", "U4", "e_model",
                          "crashed"})
      c.push_back(n + f);
  }
  return c;
}

std::vector<double> Simulation::log_row() const {
  std::vector<double> r{time_s()};
  if (spec_.formation.enabled) {
    r.push_back(std::isfinite(d_min_now_) ? d_min_now_ : NAN);
    r.push_back(circle_out_.g);
    r.push_back(circle_out_.theta_bias);
  }
  for (const auto& v : vehicles_) {
    const engine::BodyState s = world_.state(v->body);
    const Eigen::Vector3d rpy = vehicles::EulerZYX(s.q_WB);
    const Eigen::Vector3d w = s.w_WB_B();
    const Eigen::Vector3d tgt = v->cmd.head<3>();
    const vehicles::Vec4 U = vehicles::Unmix(v->model, v->command_N);
    const double lhat = v->loop ? vehicles::CollectiveHealthEstimate(*v->loop, v->loop_state) : 1.0;
    const double e_model = v->loop && v->loop_state.law.e.size() ? v->loop_state.law.e.norm() : 0.0;
    const vehicles::Vec4 T = v->rotors.effective_thrust();
    for (double x : {s.p_WB.x(), s.p_WB.y(), s.p_WB.z(), rpy.x(), rpy.y(), rpy.z(), s.v_WB_W.x(), s.v_WB_W.y(),
                     s.v_WB_W.z(), w.x(), w.y(), w.z(), tgt.x(), tgt.y(), tgt.z(), T[0], T[1], T[2], T[3],
                     v->applied_N[0], v->applied_N[1], v->applied_N[2], v->applied_N[3], v->rotors.lambda[0],
                     v->rotors.lambda[1], v->rotors.lambda[2], v->rotors.lambda[3], lhat, U[0], U[1], U[2], U[3],
                     e_model, v->crashed ? 1.0 : 0.0})
      r.push_back(x);
  }
  return r;
}

namespace {

// The diagnosis: the fault, the run's seed, scenario, content hash and
// build, and (when given) the last logged rows under their column names.
nlohmann::json FaultJson(const Fault& f, const RunSummary& run, const std::vector<std::string>& columns,
                         const std::vector<std::vector<double>>& rows) {
  nlohmann::json j;
  j["vehicle"] = f.vehicle_name;
  j["vehicle_index"] = f.vehicle;
  j["variable"] = f.variable;
  j["value"] = NumberJson(f.value);
  j["bound"] = NumberJson(f.bound);
  j["t_s"] = f.t_s;
  j["step"] = f.step;
  j["diagnosis"] = f.describe();
  if (columns.empty()) return j;
  j["seed"] = run.seed;
  j["scenario"] = run.scenario;
  j["source"] = run.source;
  j["scenario_hash"] = run.scenario_hash;
  j["build"] = run.build;
  j["columns"] = columns;
  nlohmann::json states = nlohmann::json::array();
  for (const auto& r : rows) {
    nlohmann::json row = nlohmann::json::array();
    for (double v : r) row.push_back(NumberJson(v));
    states.push_back(row);
  }
  j["last_states"] = states;  // the last logged rows, oldest first; the last is the state at the fault
  return j;
}

}  // namespace

RunSummary Simulation::run(const RunOptions& opts) {
  const auto t0 = std::chrono::steady_clock::now();
  std::unique_ptr<engine::CsvLog> log;
  if (!opts.out_dir.empty()) {
    std::filesystem::create_directories(opts.out_dir);
    // Outputs of an earlier run in the same folder would look like this one's.
    std::filesystem::remove(opts.out_dir + "/summary.json");
    std::filesystem::remove(opts.out_dir + "/timeseries.csv");
    std::filesystem::remove(opts.out_dir + "/fault.json");
    if (spec_.outputs.timeseries) log = std::make_unique<engine::CsvLog>(opts.out_dir + "/timeseries.csv", log_columns());
  }
  const long long total = engine::WholeSteps(spec_.duration_s, spec_.dt_s) >= 0
                              ? engine::WholeSteps(spec_.duration_s, spec_.dt_s)
                              : static_cast<long long>(std::ceil(spec_.duration_s / spec_.dt_s));
  const long long progress_every = std::max(1LL, total / 20);
  const bool tty = opts.progress && isatty(fileno(stderr));
  // The last logged rows, for the diagnosis of a numerical fault.
  std::deque<std::vector<double>> recent;
  auto log_now = [&] {
    recent.push_back(log_row());
    if (recent.size() > kFaultRows) recent.pop_front();
    if (log) log->row(recent.back());
  };
  log_now();
  if (opts.observer) opts.observer(*this);
  double first_failure_s = NAN;
  while (step_ < total) {
    step();
    if (fault_) {  // the state at the fault is the last row of the time series
      log_now();
      break;
    }
    if (opts.stop_after_failure_s >= 0) {
      if (std::isnan(first_failure_s))
        for (const auto& e : events_)
          if (e.kind == "failure") {
            first_failure_s = e.t_s;
            break;
          }
      if (!std::isnan(first_failure_s) && time_s() >= first_failure_s + opts.stop_after_failure_s - 0.5 * spec_.dt_s)
        break;
    }
    if (opts.observer) opts.observer(*this);
    if (log_rate_.due(step_)) log_now();
    if (tty && step_ % progress_every == 0)
      std::fprintf(stderr, "\r  %s: t = %.1f / %.1f s (%3.0f%%)", spec_.name.c_str(), time_s(), spec_.duration_s,
                   100.0 * step_ / total);
  }
  if (tty) std::fprintf(stderr, "\n");

  RunSummary s;
  s.scenario = spec_.name;
  s.source = opts.scenario_path.empty() ? spec_.source : opts.scenario_path;
  s.build = BuildHash();
  s.seed = spec_.seed;
  s.scenario_text = spec_.text;
  s.scenario_hash = spec_.content_hash;
  s.overrides = spec_.overrides;
  s.command = opts.command;
  s.fault = fault_;
  s.simulated_s = time_s();
  s.steps = step_;
  s.state_hash = state_hash();
  for (size_t i = 0; i < vehicles_.size(); ++i) {
    metrics_[i].final_position_m = world_.state(vehicles_[i]->body).p_WB;
    metrics_[i].rms_position_error_m = std::sqrt(sq_error_sum_[i] / std::max(1LL, error_samples_));
    metrics_[i].flight = ComputeMetrics(vehicles_[i]->trace);
  }
  s.vehicles = metrics_;
  s.events = events_;
  s.swarm = swarm_;
  s.swarm.tracking_error = std::sqrt(swarm_.tracking_error);
  s.swarm.formation_error = std::sqrt(swarm_.formation_error);
  s.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (log) log->close();
  if (!opts.out_dir.empty() && spec_.outputs.summary) engine::WriteJsonAtomic(opts.out_dir + "/summary.json", s.to_json());
  if (!opts.out_dir.empty() && fault_)
    engine::WriteJsonAtomic(opts.out_dir + "/fault.json",
                            FaultJson(*fault_, s, log_columns(), std::vector<std::vector<double>>(recent.begin(), recent.end())));
  return s;
}

nlohmann::json RunSummary::to_json() const {
  nlohmann::json j;
  j["scenario"] = scenario;
  j["source"] = source;
  j["build"] = build;
  j["seed"] = seed;
  j["scenario_hash"] = scenario_hash;
  j["overrides"] = overrides;
  j["command"] = command;
  j["status"] = fault ? "numerical_fault" : "ok";
  if (fault) j["fault"] = FaultJson(*fault, *this, {}, {});
  j["simulated_s"] = simulated_s;
  j["steps"] = steps;
  j["wall_s"] = wall_s;
  j["realtime_factor"] = wall_s > 0 ? simulated_s / wall_s : 0.0;
  j["state_hash"] = state_hash;
  auto finite = [](double x) { return std::isfinite(x) && std::abs(x) < 1e299 ? nlohmann::json(x) : nlohmann::json(); };
  for (const auto& v : vehicles) {
    nlohmann::json m;
    m["name"] = v.name;
    m["crashed"] = v.crashed;
    m["crash_time_s"] = v.crashed ? nlohmann::json(v.crash_time_s) : nlohmann::json();
    m["max_position_error_m"] = v.max_position_error_m;
    m["rms_position_error_m"] = v.rms_position_error_m;
    m["min_separation_m"] = finite(v.min_separation_m);
    m["nearest_object"] = v.nearest_object;
    m["min_vehicle_separation_m"] = finite(v.min_vehicle_separation_m);
    m["final_position_m"] = {v.final_position_m.x(), v.final_position_m.y(), v.final_position_m.z()};
    m["flight"] = ToJson(v.flight);
    j["vehicles"].push_back(m);
  }
  if (swarm.enabled) {
    auto fin = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); };
    nlohmann::json sw;
    sw["failed_vehicle"] = swarm.failed_vehicle;
    sw["failure_time_s"] = fin(swarm.failure_time_s);
    sw["tracking_error"] = swarm.tracking_error;
    sw["formation_error"] = swarm.formation_error;
    sw["d_min_m"] = fin(swarm.d_min_m);
    sw["d_min_time_s"] = fin(swarm.d_min_time_s);
    sw["departure_radius_m"] = swarm.departure_radius_m;
    sw["vehicle_collisions"] = swarm.vehicle_collisions;
    sw["obstacle_collisions"] = swarm.obstacle_collisions;
    sw["collisions_by_class"] = swarm.collisions;
    j["swarm"] = sw;
  }
  j["events"] = nlohmann::json::array();
  for (const auto& e : events)
    j["events"].push_back({{"t_s", e.t_s}, {"vehicle", e.vehicle}, {"kind", e.kind}, {"detail", e.detail}});
  j["scenario_text"] = scenario_text;  // what `raven run summary.json` reads back
  return j;
}

}  // namespace raven::worlds
