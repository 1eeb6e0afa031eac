// Outputs: the run loop (run()), the time series and its columns, the
// state hash, summary.json (RunSummary::to_json) and the diagnosis of a
// numerical fault (fault.json).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>

#include <unistd.h>

#include "worlds/sim/resolved.h"
#include "worlds/sim/timeseries_schema.h"
#include "worlds/sim/internal/vehicle.h"

namespace raven::worlds {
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

// The time series of a run (when written, or handed to RunOptions::on_row)
// and its last rows, kept for the diagnosis of a numerical fault.
struct Simulation::Recorder {
  std::unique_ptr<engine::CsvLog> log;
  std::deque<std::vector<double>> recent;
  const std::function<void(const std::vector<double>&)>* on_row = nullptr;

  // Records the simulation's current row.
  void record(const Simulation& sim) {
    recent.push_back(sim.log_row());
    if (recent.size() > kFaultRows) recent.pop_front();
    if (log) log->row(recent.back());
    if (on_row && *on_row) (*on_row)(recent.back());
  }
};

RunSummary Simulation::run(const RunOptions& opts) {
  const auto t0 = std::chrono::steady_clock::now();
  Recorder rec;
  rec.on_row = &opts.on_row;
  engine::OutputLock lock;
  const std::string dir = opts.out_dir;
  if (!dir.empty()) {
    std::filesystem::create_directories(dir);
    // One writer per result; a compare's run is under its compare's lock.
    if (!opts.publication)
      if (const std::string busy = engine::TakeOutputLock(dir, "run", &lock); !busy.empty())
        throw std::runtime_error(busy);
    // An earlier run's files stay, complete, under their names until this
    // run's are all written (an interrupt while flying loses nothing).
    if (spec_.outputs.timeseries) rec.log = std::make_unique<engine::CsvLog>(dir + "/timeseries.csv", log_columns());
  }
  fly(opts, rec);
  RunSummary s = summarize(opts);
  s.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  engine::Publication pub;
  if (rec.log) {
    pub.stage(rec.log->finish(), dir + "/timeseries.csv");
    s.files.push_back("timeseries.csv");
    // Each column's unit, frame and meaning, beside the complete time series.
    engine::AtomicFile schema(dir + "/timeseries.schema.json");
    schema.write(TimeseriesSchema(log_columns()).dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
    pub.stage(schema.close(), schema.path());
    s.files.push_back("timeseries.schema.json");
  }
  if (!dir.empty() && fault_) {
    engine::AtomicFile f(dir + "/fault.json");
    f.write(FaultJson(*fault_, s, log_columns(), std::vector<std::vector<double>>(rec.recent.begin(), rec.recent.end()))
                .dump(2, ' ', false, nlohmann::json::error_handler_t::replace) +
            "\n");
    pub.stage(f.close(), f.path());
  }
  if (!dir.empty() && spec_.outputs.summary) {
    // The scenario with every key filled in: `raven run` of it flies this run again.
    engine::AtomicFile resolved(dir + "/" + kResolvedScenarioFile);
    s.scenario_resolved = ResolvedScenario(*this);
    resolved.write(s.scenario_resolved);
    pub.stage(resolved.close(), resolved.path());
    s.files.push_back(kResolvedScenarioFile);
  }
  if (!dir.empty() && spec_.outputs.summary) {
    // Last: a summary.json beside them says the files are one run's.
    engine::AtomicFile f(dir + "/summary.json");
    // A path or argument that is not UTF-8 (a Latin-1 file name) is shown
    // with U+FFFD in the JSON rather than losing the flown run.
    f.write(s.to_json().dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
    pub.stage(f.close(), f.path());
    s.files.push_back("summary.json");
  }
  if (!dir.empty() && fault_) s.files.push_back("fault.json");
  if (!dir.empty()) {
    // An earlier run's outputs that this one does not replace would look like this one's.
    for (const char* name :
         {"timeseries.csv", "timeseries.schema.json", "fault.json", kResolvedScenarioFile, "summary.json"})
      pub.retire(dir + "/" + name);
    if (opts.publication)
      opts.publication->append(std::move(pub));
    else
      pub.publish();
  }
  return s;
}

// Steps to the end of the run (its duration, a fault, or the end of the
// window after the first failure), observing, logging and reporting progress.
void Simulation::fly(const RunOptions& opts, Recorder& rec) {
  const long long total = engine::WholeSteps(spec_.duration_s, spec_.dt_s) >= 0
                              ? engine::WholeSteps(spec_.duration_s, spec_.dt_s)
                              : static_cast<long long>(std::ceil(spec_.duration_s / spec_.dt_s));
  const long long progress_every = std::max(1LL, total / 20);
  const bool tty = opts.progress && isatty(fileno(stderr));
  rec.record(*this);
  if (opts.observer) opts.observer(*this);
  double first_failure_s = NAN;
  while (step_ < total) {
    step();
    if (fault_) {  // the state at the fault is the last row of the time series
      rec.record(*this);
      break;
    }
    if (failure_window_over(opts, &first_failure_s)) break;
    if (opts.observer) opts.observer(*this);
    if (log_rate_.due(step_)) rec.record(*this);
    if (opts.stop && opts.stop()) break;
    if (tty && step_ % progress_every == 0)
      std::fprintf(stderr, "\r  %s: t = %.1f / %.1f s (%3.0f%%)", spec_.name.c_str(), time_s(), spec_.duration_s,
                   100.0 * step_ / total);
  }
  if (tty) std::fprintf(stderr, "\n");
}

// True once opts.stop_after_failure_s (if set) has passed since the first
// failure event, whose time is kept in *first_failure_s.
bool Simulation::failure_window_over(const RunOptions& opts, double* first_failure_s) const {
  if (opts.stop_after_failure_s < 0) return false;
  if (std::isnan(*first_failure_s))
    for (const auto& e : events_)
      if (e.kind == "failure") {
        *first_failure_s = e.t_s;
        break;
      }
  return !std::isnan(*first_failure_s) && time_s() >= *first_failure_s + opts.stop_after_failure_s - 0.5 * spec_.dt_s;
}

// The run's summary: what reproduces it, where it ended, every vehicle's
// figures, the events and the swarm's figures (wall time aside).
RunSummary Simulation::summarize(const RunOptions& opts) {
  RunSummary s;
  s.scenario = spec_.name;
  s.dynamics = vehicles::DynamicsName(spec_.physics.dynamics);
  s.source = opts.scenario_path.empty() ? spec_.origin.source : opts.scenario_path;
  s.build = BuildHash();
  s.seed = spec_.seed;
  s.scenario_text = spec_.origin.text;
  s.scenario_hash = spec_.origin.content_hash;
  s.overrides = spec_.origin.overrides;
  s.command = opts.command;
  {
    bool same = true;
    for (const auto& v : spec_.vehicles) same = same && v.controller.type == spec_.vehicles.front().controller.type;
    for (const auto& v : spec_.vehicles) {
      if (same) {
        s.inner_loop = v.controller.type;
        break;
      }
      s.inner_loop += (s.inner_loop.empty() ? "" : ",") + v.name + ":" + v.controller.type;
    }
    if (spec_.formation.enabled) s.outer_loop = spec_.formation.circle.adaptive ? "adaptive" : "baseline";
  }
  s.fault = fault_;
  s.simulated_s = time_s();
  s.steps = step_;
  s.state_hash = state_hash();
  for (size_t i = 0; i < vehicles_.size(); ++i) {
    metrics_[i].final_position_m = vehicles_[i]->body_state().p_WB;
    metrics_[i].rms_position_error_m = std::sqrt(sq_error_sum_[i] / std::max(1LL, error_samples_));
    metrics_[i].flight =
        ComputeMetrics(vehicles_[i]->state.trace, {}, FlightEnd{metrics_[i].down_time_s, fault_ ? fault_->t_s : NAN});
  }
  s.vehicles = metrics_;
  s.events = events_;
  s.swarm = swarm_;
  if (spec_.health.enabled) s.health = spec_.health.monitor;
  if (spec_.formation.enabled && spec_.mission.manager.policy != formation::MissionPolicy::kNone) {
    const formation::MissionConfig& mc = spec_.mission.manager;
    nlohmann::json m;
    m["policy"] = formation::MissionPolicyName(mc.policy);
    m["decisions"] = nlohmann::json::array();
    for (const formation::MissionAction& a : formation_.mission_actions)
      m["decisions"].push_back({{"t_s", Tidy(a.t_s)},
                                {"vehicle", a.vehicle >= 0 ? spec_.vehicles[a.vehicle].name : "formation"},
                                {"action", a.what}});
    m["retired"] = nlohmann::json::array();
    for (size_t i = 0; i < vehicles_.size(); ++i)
      if (formation_.mission.retired.size() == vehicles_.size() && formation_.mission.retired[i])
        m["retired"].push_back({{"name", spec_.vehicles[i].name}, {"t_s", Tidy(formation_.mission.way_out[i].t0_s)}});
    m["slowed_s"] = Tidy(formation_.slowed_s);
    s.mission = m;
  }
  if (formation_.comm_limited) {
    const formation::CommConfig& cc = spec_.formation.comm;
    nlohmann::json c;
    c["graph"] = formation::CommGraphName(cc.graph);
    if (cc.graph == formation::CommGraph::kRange) c["range_m"] = cc.range_m;
    c["delay_s"] = cc.delay_s;
    c["drop_rate"] = cc.drop_rate;
    c["eta_consensus"] = cc.eta_consensus;
    c["forget_s"] = cc.forget_s;
    c["messages_sent"] = formation_.comm.sent;
    c["messages_dropped"] = formation_.comm.dropped;
    c["vehicles"] = nlohmann::json::array();
    const long long samples = formation_.comm_samples;
    for (size_t i = 0; i < vehicles_.size(); ++i)
      c["vehicles"].push_back({{"name", spec_.vehicles[i].name},
                               {"others_heard_mean", Tidy(samples ? formation_.comm_heard_sum[i] / samples : 0.0)},
                               {"oldest_message_s", Tidy(formation_.comm_max_age_s[i])}});
    s.communication = c;
  }
  s.swarm.tracking_error = std::sqrt(swarm_.tracking_error);
  s.swarm.formation_error = std::sqrt(swarm_.formation_error);
  s.swarm.phase_tracking_error = std::sqrt(swarm_.phase_tracking_error);
  // The failed vehicle's departure radius runs to the end of the mission: a
  // wreck's or a faulted run's is absent (as FlightMetrics, metrics.h).
  if (s.swarm.enabled && s.swarm.failed_vehicle >= 0) {
    const VehicleMetrics& fv = metrics_[s.swarm.failed_vehicle];
    s.swarm.failed_vehicle_down = fv.down;
    s.swarm.failed_vehicle_down_time_s = fv.down_time_s;
    char b[80] = "";
    if (fault_)
      std::snprintf(b, sizeof b, "numerical fault at %.2f s", fault_->t_s);
    else if (fv.down)
      std::snprintf(b, sizeof b, "vehicle down at %.2f s", fv.down_time_s);
    else if (std::isnan(swarm_.failure_time_s))
      std::snprintf(b, sizeof b, "no failure by the end (%.2f s)", time_s());
    if (b[0]) {
      s.swarm.departure_radius_m = NAN;
      s.swarm.departure_absent_reason = b;
    }
  }
  return s;
}

std::string Simulation::state_hash() const {
  engine::StateHasher h;
  for (const auto& v : vehicles_) {
    const engine::BodyState& s = v->body_state();
    h.add_all(s.p_WB);
    h.add_all(s.q_WB.coeffs());
    h.add_all(s.v_WB_W);
    h.add_all(s.w_WB_W);
    h.add_all(v->state.rotors.thrust_N);
  }
  return h.hex();
}

// The time series' columns. T1..T4: effective thrust (lambda * T);
// T1_applied..T4_applied: the thrust command reaching the motors after the
// delay line; x_cmd..z_cmd: the position command; yaw_cmd: the heading
// command [rad] (the inner loops set no roll or pitch command). `down` is 1 from the step
// the rest was confirmed (kDownHoldS after it began; the summary's
// down_time_s and the `down` event give its start).
std::vector<std::string> Simulation::log_columns() const {
  std::vector<std::string> c{"t"};
  if (spec_.formation.enabled) {
    c.push_back("d_min");
    c.push_back("formation.g");
    c.push_back("formation.bias");
  }
  for (const auto& v : vehicles_) {
    const std::string n = v->model.spec->name + ".";
    for (const char* f :
         {"x",       "y",       "z",       "roll",    "pitch",      "yaw",        "vx",         "vy",
          "vz",      "p",       "q",       "r",       "x_cmd",      "y_cmd",      "z_cmd",      "yaw_cmd",
          "T1",      "T2",      "T3",      "T4",      "T1_applied", "T2_applied", "T3_applied", "T4_applied",
          "lambda1", "lambda2", "lambda3", "lambda4", "lambda_hat", "U1",         "U2",         "U3",
          "U4",      "e_model", "crashed", "down"})
      c.push_back(n + f);
  }
  // The health monitor and the mission manager, when on: each
  // vehicle's decision (1 degraded), its tracking error as the monitor read
  // it [m], 1 once retired; the formation's time scale (mission.slow).
  if (spec_.health.enabled) {
    for (const auto& v : vehicles_)
      for (const char* f : {"degraded", "track_error", "retired"}) c.push_back(v->model.spec->name + "." + f);
    if (spec_.formation.enabled) c.push_back("formation.rate");
  }
  // The wind (key wind), when on: its velocity at each vehicle [m/s].
  if (spec_.air.wind.enabled)
    for (const auto& v : vehicles_)
      for (const char* f : {"wind_x", "wind_y", "wind_z"}) c.push_back(v->model.spec->name + "." + f);
  // outputs.adaptive: each adaptive law's estimates, entry by entry
  // (theta_hat_ROW_COL of the N x m theta_hat, Lambda_hat_I of its diagonal).
  if (spec_.outputs.adaptive)
    for (const auto& v : vehicles_) {
      if (!v->model.loop) continue;
      const control::AdaptiveState& a = v->state.loop.law;
      const std::string n = v->model.spec->name + ".";
      for (Eigen::Index i = 0; i < a.theta_hat.rows(); ++i)
        for (Eigen::Index j = 0; j < a.theta_hat.cols(); ++j)
          c.push_back(n + "theta_hat_" + std::to_string(i) + "_" + std::to_string(j));
      for (Eigen::Index i = 0; i < a.Lambda_hat.size(); ++i) c.push_back(n + "Lambda_hat_" + std::to_string(i));
    }
  return c;
}

std::vector<double> Simulation::log_row() const {
  std::vector<double> r{time_s()};
  if (spec_.formation.enabled) {
    r.push_back(std::isfinite(seps_.d_min_now) ? seps_.d_min_now : NAN);
    r.push_back(formation_.circle_out.g);
    r.push_back(formation_.circle_out.theta_bias);
  }
  for (const auto& v : vehicles_) {
    const VehicleModel& m = v->model;
    const VehicleState& vs = v->state;
    const engine::BodyState& s = v->body_state();
    const Eigen::Vector3d rpy = vehicles::EulerZYX(s.q_WB);
    const Eigen::Vector3d w = s.w_WB_B();
    const Eigen::Vector3d tgt = vs.cmd.head<3>();
    const vehicles::Vec4 U = vehicles::Unmix(m.rotors, vs.command_N);
    const double lhat = m.loop ? vehicles::CollectiveHealthEstimate(*m.loop, vs.loop) : 1.0;
    const double e_model = m.loop && vs.loop.law.e.size() ? vs.loop.law.e.norm() : 0.0;
    const vehicles::Vec4 T = vs.rotors.effective_thrust();
    const vehicles::Vec4& A = vs.applied_N;
    const vehicles::Vec4& L = vs.rotors.lambda;
    for (double x : {s.p_WB.x(),
                     s.p_WB.y(),
                     s.p_WB.z(),
                     rpy.x(),
                     rpy.y(),
                     rpy.z(),
                     s.v_WB_W.x(),
                     s.v_WB_W.y(),
                     s.v_WB_W.z(),
                     w.x(),
                     w.y(),
                     w.z(),
                     tgt.x(),
                     tgt.y(),
                     tgt.z(),
                     vs.cmd[3],
                     T[0],
                     T[1],
                     T[2],
                     T[3],
                     A[0],
                     A[1],
                     A[2],
                     A[3],
                     L[0],
                     L[1],
                     L[2],
                     L[3],
                     lhat,
                     U[0],
                     U[1],
                     U[2],
                     U[3],
                     e_model,
                     vs.crashed ? 1.0 : 0.0,
                     vs.down ? 1.0 : 0.0})
      r.push_back(x);
  }
  if (spec_.health.enabled) {
    for (size_t i = 0; i < vehicles_.size(); ++i) {
      const VehicleState& vs = vehicles_[i]->state;
      r.push_back(vs.health.degraded ? 1.0 : 0.0);
      r.push_back(vs.track_error_m);
      r.push_back(retired(static_cast<int>(i)) ? 1.0 : 0.0);
    }
    if (spec_.formation.enabled) r.push_back(formation_.mission_rate);
  }
  for (const engine::WindAt& w : winds_)
    for (int k = 0; k < 3; ++k) r.push_back(w.last()[k]);
  if (spec_.outputs.adaptive)  // in log_columns()'s order
    for (const auto& v : vehicles_) {
      if (!v->model.loop) continue;
      const control::AdaptiveState& a = v->state.loop.law;
      for (Eigen::Index i = 0; i < a.theta_hat.rows(); ++i)
        for (Eigen::Index j = 0; j < a.theta_hat.cols(); ++j) r.push_back(a.theta_hat(i, j));
      for (Eigen::Index i = 0; i < a.Lambda_hat.size(); ++i) r.push_back(a.Lambda_hat[i]);
    }
  return r;
}

namespace {

// The health monitor's figures: its settings, and per vehicle its first
// failure (from the events), its decisions (worlds/sim/control.cpp).
nlohmann::json HealthJson(const formation::HealthConfig& hc, const std::vector<VehicleMetrics>& vehicles,
                          const std::vector<Event>& events) {
  nlohmann::json h;
  h["monitor"] = {{"degraded_below", hc.degraded_below},
                  {"healthy_above", hc.healthy_above},
                  {"dwell_s", hc.dwell_s},
                  {"clear_dwell_s", hc.clear_dwell_s}};
  if (std::isfinite(hc.track_error_above_m)) {
    h["monitor"]["track_error_above_m"] = hc.track_error_above_m;
    h["monitor"]["track_error_healthy_m"] = hc.track_error_healthy_m;
  }
  h["vehicles"] = nlohmann::json::array();
  int false_total = 0;
  auto fig = [](double x) { return std::isnan(x) ? nlohmann::json() : nlohmann::json(Tidy(x)); };
  for (const VehicleMetrics& v : vehicles) {
    double failure = NAN;
    for (const Event& e : events)
      if (e.vehicle == v.name && e.kind == "failure") {
        failure = e.t_s;
        break;
      }
    false_total += v.false_detections;
    h["vehicles"].push_back({{"name", v.name},
                             {"failure_time_s", fig(failure)},
                             {"first_degraded_s", fig(v.first_degraded_s)},
                             {"detection_delay_s", fig(v.detection_delay_s)},
                             {"degraded_decisions", v.degraded_decisions},
                             {"false_detections", v.false_detections}});
  }
  h["false_detections"] = false_total;
  return h;
}

}  // namespace

nlohmann::json RunSummary::to_json() const {
  nlohmann::json j;
  j["scenario"] = scenario;
  j["dynamics"] = dynamics;
  j["source"] = source;
  j["build"] = build;
  j["seed"] = seed;
  j["scenario_hash"] = scenario_hash;
  j["overrides"] = overrides;
  j["command"] = command;
  j["inner_loop"] = inner_loop;
  j["outer_loop"] = outer_loop.empty() ? nlohmann::json() : nlohmann::json(outer_loop);
  j["status"] = fault ? "numerical_fault" : "ok";
  if (fault) j["fault"] = FaultJson(*fault, *this, {}, {});
  j["simulated_s"] = Tidy(simulated_s);
  j["steps"] = steps;
  j["wall_s"] = Tidy(wall_s);
  j["realtime_factor"] = wall_s > 0 ? Tidy(simulated_s / wall_s) : 0.0;
  j["state_hash"] = state_hash;
  for (const auto& v : vehicles) {
    nlohmann::json m;
    m["name"] = v.name;
    m["crashed"] = v.crashed;
    m["crash_time_s"] = v.crashed ? nlohmann::json(v.crash_time_s) : nlohmann::json();
    m["down"] = v.down;
    m["down_time_s"] = v.down ? FigureJson(v.down_time_s) : nlohmann::json();
    m["left_room"] = v.left_room;
    m["left_room_time_s"] = v.left_room ? FigureJson(v.left_room_time_s) : nlohmann::json();
    m["max_position_error_m"] = Tidy(v.max_position_error_m);
    m["rms_position_error_m"] = Tidy(v.rms_position_error_m);
    m["min_separation_m"] = FigureJson(v.min_separation_m);
    m["nearest_object"] = v.nearest_object;
    m["min_vehicle_separation_m"] = FigureJson(v.min_vehicle_separation_m);
    m["final_position_m"] = {Tidy(v.final_position_m.x()), Tidy(v.final_position_m.y()), Tidy(v.final_position_m.z())};
    m["flight"] = ToJson(v.flight);
    j["vehicles"].push_back(m);
  }
  if (swarm.enabled) {
    nlohmann::json sw;
    sw["failed_vehicle"] = swarm.failed_vehicle;
    sw["failure_time_s"] = FigureJson(swarm.failure_time_s);
    sw["tracking_error"] = Tidy(swarm.tracking_error);
    sw["formation_error"] = Tidy(swarm.formation_error);
    sw["phase_tracking_error"] = Tidy(swarm.phase_tracking_error);
    sw["d_min_m"] = FigureJson(swarm.d_min_m);
    sw["d_min_time_s"] = FigureJson(swarm.d_min_time_s);
    sw["departure_radius_m"] = FigureJson(swarm.departure_radius_m);
    sw["departure_radius_absent_reason"] =
        swarm.departure_absent_reason.empty() ? nlohmann::json() : nlohmann::json(swarm.departure_absent_reason);
    sw["failed_vehicle_down"] = swarm.failed_vehicle_down;
    sw["failed_vehicle_down_time_s"] =
        swarm.failed_vehicle_down ? FigureJson(swarm.failed_vehicle_down_time_s) : nlohmann::json();
    sw["vehicle_collisions"] = swarm.vehicle_collisions;
    sw["obstacle_collisions"] = swarm.obstacle_collisions;
    sw["vehicles_left_room"] = swarm.vehicles_left_room;
    sw["collisions_by_class"] = swarm.collisions;
    j["swarm"] = sw;
  }
  if (health) j["health"] = HealthJson(*health, vehicles, events);
  if (!mission.is_null()) j["mission"] = mission;
  if (!communication.is_null()) j["communication"] = communication;
  j["events"] = nlohmann::json::array();
  for (const auto& e : events)
    j["events"].push_back({{"t_s", Tidy(e.t_s)}, {"vehicle", e.vehicle}, {"kind", e.kind}, {"detail", e.detail}});
  j["scenario_text"] = scenario_text;  // what `raven run summary.json` reads back
  if (!scenario_resolved.empty()) j["scenario_resolved"] = scenario_resolved;
  return j;
}

}  // namespace raven::worlds
