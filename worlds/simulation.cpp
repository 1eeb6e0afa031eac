#include "worlds/simulation.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <unistd.h>

#include "vehicles/quadrotor.h"

namespace raven::worlds {

struct Simulation::Vehicle {
  const VehicleSpec* spec;
  vehicles::RotorSetModel model;
  engine::BodyHandle body;
  int collision_id = -1;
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

  Vehicle(const VehicleSpec& s, const WorldSpec& w, int delay_steps, int index)
      : spec(&s),
        model(vehicles::RotorSetModel::FromParams(s.params, w.gravity_mps2)),
        delay(delay_steps, vehicles::Vec4::Constant(s.params.mass_kg * w.gravity_mps2 / 4.0)),
        noise_rng(w.seed, "sensor_noise/" + std::to_string(index)) {}
};

namespace {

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
  auto add_static = [&](const std::string& name, const engine::ShapeSpec& shape, const Eigen::Vector3d& p) {
    engine::BodyDef d;
    d.name = name;
    d.shape = shape;
    d.p_WB = p;
    static_bodies_.push_back(world_.add_body(d));
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    if (shape.type != engine::ShapeType::kPlane) X.translation() = p;
    collision_.add(name, shape, X);
  };
  using engine::ShapeSpec;
  add_static("floor", ShapeSpec::Plane(Eigen::Vector3d::UnitZ(), 0.0), Eigen::Vector3d::Zero());
  if (spec.room.walls) {
    const double hx = spec.room.size_m.x() / 2, hy = spec.room.size_m.y() / 2;
    add_static("wall+x", ShapeSpec::Plane(-Eigen::Vector3d::UnitX(), -hx), Eigen::Vector3d::Zero());
    add_static("wall-x", ShapeSpec::Plane(Eigen::Vector3d::UnitX(), -hx), Eigen::Vector3d::Zero());
    add_static("wall+y", ShapeSpec::Plane(-Eigen::Vector3d::UnitY(), -hy), Eigen::Vector3d::Zero());
    add_static("wall-y", ShapeSpec::Plane(Eigen::Vector3d::UnitY(), -hy), Eigen::Vector3d::Zero());
  }
  for (const auto& o : spec.obstacles) {
    if (o.type == "pillar")
      add_static(o.name, ShapeSpec::Cylinder(o.radius_m, o.height_m),
                 o.position_m + Eigen::Vector3d(0, 0, o.height_m / 2));
    else
      add_static(o.name, ShapeSpec::Box(o.size_m), o.position_m);
  }

  const int delay_steps = engine::WholeSteps(spec.delay_s, spec.dt_s);
  // Vehicles point into spec_ (this object's own copy), never into `spec`.
  for (size_t i = 0; i < spec_.vehicles.size(); ++i) {
    const VehicleSpec& vs = spec_.vehicles[i];
    auto v = std::make_unique<Vehicle>(vs, spec_, delay_steps, static_cast<int>(i));
    v->body = world_.add_body(vehicles::MakeBodyDef(vs.params, vs.name, vs.position_m, vs.yaw_rad));
    v->collision_id = collision_.add(vs.name, vehicles::CollisionShape(vs.params), Pose(world_.state(v->body)));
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
            vs.controller.inner, v->model, 1.0 / spec.rates.controller_hz, spec.delay_s, nl));
      } catch (const std::invalid_argument& e) {
        throw ScenarioError(spec.source + ": error: vehicles." + std::to_string(i) + ".controller: " + e.what());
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
}

Simulation::~Simulation() = default;

double Simulation::time_s() const { return step_ * spec_.dt_s; }

void Simulation::sense_and_control() {
  const double t = time_s();
  for (auto& v : vehicles_) {
    if (sensor_rate_.due(step_)) v->meas = vehicles::Measure(world_.state(v->body), t, spec_.noise, v->noise_rng);
    if (controller_rate_.due(step_) && !v->crashed) {
      v->cmd = CommandAt(v->spec->controller, t);
      const vehicles::Vec4 U =
          v->loop ? vehicles::UpdateInnerLoop(*v->loop, v->loop_state, v->meas, v->cmd, t)
                  : vehicles::HoverPd(v->model, vehicles::HoverPdGains{}, v->meas, v->cmd.head<3>(), v->cmd[3]);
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
  for (auto& v : vehicles_) collision_.set_pose(v->collision_id, Pose(world_.state(v->body)));
  for (size_t i = 0; i < vehicles_.size(); ++i) {
    VehicleMetrics& m = metrics_[i];
    const engine::NearestResult r = collision_.nearest(vehicles_[i]->collision_id);
    if (r.other >= 0 && r.distance_m < m.min_separation_m) {
      m.min_separation_m = r.distance_m;
      m.nearest_object = collision_.name(r.other);
    }
    for (size_t j = 0; j < vehicles_.size(); ++j) {
      if (j == i) continue;
      const double d = collision_.distance(vehicles_[i]->collision_id, vehicles_[j]->collision_id);
      m.min_vehicle_separation_m = std::min(m.min_vehicle_separation_m, d);
    }
  }
}

void Simulation::step() {
  sense_and_control();
  const double t = time_s();
  for (size_t i = 0; i < vehicles_.size(); ++i) {
    Vehicle& v = *vehicles_[i];
    const bool failed = vehicles::ApplyFailures(spec_.failures, static_cast<int>(i), t, v.rotors);
    if (failed && !v.failure_reported) {
      v.failure_reported = true;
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
  }
  world_.step();
  ++step_;
  check_crashes();
  if (collision_rate_.due(step_)) query_separations();
  for (size_t i = 0; i < vehicles_.size(); ++i) {
    const double e = (vehicles_[i]->cmd.head<3>() - world_.state(vehicles_[i]->body).p_WB).norm();
    metrics_[i].max_position_error_m = std::max(metrics_[i].max_position_error_m, e);
    sq_error_sum_[i] += e * e;
  }
  ++error_samples_;
}

engine::BodyState Simulation::vehicle_state(int i) const { return world_.state(vehicles_.at(i)->body); }
const vehicles::RotorSetState& Simulation::rotor_state(int i) const { return vehicles_.at(i)->rotors; }
const std::vector<TraceSample>& Simulation::trace(int i) const { return vehicles_.at(i)->trace; }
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

RunSummary Simulation::run(const RunOptions& opts) {
  const auto t0 = std::chrono::steady_clock::now();
  std::unique_ptr<engine::CsvLog> log;
  if (!opts.out_dir.empty()) {
    std::filesystem::create_directories(opts.out_dir);
    // Outputs of an earlier run in the same folder would look like this one's.
    std::filesystem::remove(opts.out_dir + "/summary.json");
    std::filesystem::remove(opts.out_dir + "/timeseries.csv");
    if (spec_.outputs.timeseries) log = std::make_unique<engine::CsvLog>(opts.out_dir + "/timeseries.csv", log_columns());
  }
  const long long total = engine::WholeSteps(spec_.duration_s, spec_.dt_s) >= 0
                              ? engine::WholeSteps(spec_.duration_s, spec_.dt_s)
                              : static_cast<long long>(std::ceil(spec_.duration_s / spec_.dt_s));
  const long long progress_every = std::max(1LL, total / 20);
  const bool tty = opts.progress && isatty(fileno(stderr));
  if (log) log->row(log_row());
  if (opts.observer) opts.observer(*this);
  while (step_ < total) {
    step();
    if (opts.observer) opts.observer(*this);
    if (log && log_rate_.due(step_)) log->row(log_row());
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
  s.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (log) log->close();
  if (!opts.out_dir.empty() && spec_.outputs.summary) engine::WriteJsonAtomic(opts.out_dir + "/summary.json", s.to_json());
  return s;
}

nlohmann::json RunSummary::to_json() const {
  nlohmann::json j;
  j["scenario"] = scenario;
  j["source"] = source;
  j["build"] = build;
  j["seed"] = seed;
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
  j["events"] = nlohmann::json::array();
  for (const auto& e : events)
    j["events"].push_back({{"t_s", e.t_s}, {"vehicle", e.vehicle}, {"kind", e.kind}, {"detail", e.detail}});
  return j;
}

}  // namespace raven::worlds
