// Sense and control: the motion-capture measurements, each vehicle's
// command (its scenario's steps, or the formation's waypoint), and the
// inner loops that turn them into rotor thrust commands, at their rates.
#include <algorithm>
#include <cstdio>

#include "worlds/sim/internal/stage_timer.h"
#include "worlds/sim/internal/vehicle.h"

namespace raven::worlds {

// Every vehicle's measurement, at the sensor rate.
void Simulation::sense() {
  if (!sensor_rate_.due(step_)) return;
  const double t = time_s();
  for (auto& v : vehicles_) v->state.meas = vehicles::Measure(v->body_state(), t, spec_.noise, v->state.noise_rng);
}

// Every vehicle's command now, at the controller rate: its own, then the
// formation's where a formation flies.
void Simulation::update_commands() {
  if (!controller_rate_.due(step_)) return;
  const double t = time_s();
  for (auto& v : vehicles_) v->state.cmd = CommandAt(v->model.spec->controller, t, &v->state.cmd_motion.v_W);
  outer_loop();
}

// The formation law (ch. 6): waypoints from the measured positions, as the
// mission manager (key mission) changes the slots, and as each vehicle hears
// the others (key formation.communication).
void Simulation::outer_loop() {
  if (!spec_.formation.enabled) return;
  const FormationSpec& fs = spec_.formation;
  const double t = time_s();
  const double dt = 1.0 / spec_.rates.controller_hz;
  if (t < fs.start_s) return;  // hovering on the slots until the mission starts
  const size_t N = vehicles_.size();
  std::vector<Eigen::Vector3d> pos;
  for (const auto& v : vehicles_) pos.push_back(v->state.meas.p_W);

  formation::CircleSlots slots;
  const formation::CircleSlots* changed = nullptr;  // none: the law as written
  std::vector<std::optional<formation::Waypoint>> instead;
  if (spec_.mission.manager.policy != formation::MissionPolicy::kNone) {
    std::vector<char> degraded(N);
    Eigen::VectorXd err(N);
    std::vector<Eigen::Vector3d> commanded(N);
    std::vector<Eigen::Vector2d> commanded_v(N, Eigen::Vector2d::Zero());
    for (size_t i = 0; i < N; ++i) {
      const VehicleState& s = vehicles_[i]->state;
      degraded[i] = s.health.degraded ? 1 : 0;
      err[i] = s.track_error_m;
      // Its last waypoint (where a retiring vehicle's way out starts).
      const auto& wps = formation_.circle_out.waypoints;
      commanded[i] = wps.size() == N ? Eigen::Vector3d(wps[i].x_m, wps[i].y_m, wps[i].z_m) : pos[i];
      if (wps.size() == N) commanded_v[i] = Eigen::Vector2d(wps[i].vx_mps, wps[i].vy_mps);
    }
    formation::MissionOutput mo = formation::UpdateMission(spec_.mission.manager, fs.circle, formation_.mission, t,
                                                           degraded, err, commanded, commanded_v);
    for (formation::MissionAction& a : mo.actions) {
      events_.push_back(
          Event{t, a.vehicle >= 0 ? vehicles_[a.vehicle]->model.spec->name : "formation", "mission", a.detail});
      formation_.mission_actions.push_back(std::move(a));
    }
    slots = std::move(mo.slots);
    changed = &slots;
    instead = std::move(mo.override_wp);
    if (slots.rate < 1.0) formation_.slowed_s += dt;
    formation_.mission_rate = slots.rate;
  }
  // The start's ramp: the mission's rate rises from 0 to 1 (FormationSpec::ramp_s).
  const double since = t - fs.start_s;
  if (fs.ramp_s > 0 && since < fs.ramp_s) {
    if (!changed) {
      slots = formation::CircleSlots{};
      changed = &slots;
    }
    const double u = since / fs.ramp_s;
    slots.rate *= u * u * (3.0 - 2.0 * u);
  }
  if (formation_.comm_limited) {
    formation::CommOutput co = formation::StepLimited(fs.circle, fs.comm, formation_.comm, pos, t - fs.start_s, dt,
                                                      formation_.comm_rng, changed);
    formation_.circle_out = std::move(co.law);
    ++formation_.comm_samples;
    for (size_t i = 0; i < N; ++i) {
      formation_.comm_heard_sum[i] += co.heard[i];
      formation_.comm_max_age_s[i] = std::max(formation_.comm_max_age_s[i], co.max_age_s[i]);
    }
  } else {
    formation_.circle_out = formation::Step(fs.circle, formation_.circle, pos, t - fs.start_s, dt, changed);
  }
  for (size_t i = 0; i < N; ++i) {
    const formation::Waypoint& w = i < instead.size() && instead[i] ? *instead[i] : formation_.circle_out.waypoints[i];
    vehicles_[i]->state.cmd = Eigen::Vector4d(w.x_m, w.y_m, w.z_m, w.psi_rad);
    vehicles_[i]->state.cmd_motion.v_W = Eigen::Vector2d(w.vx_mps, w.vy_mps);
    vehicles_[i]->state.cmd_motion.a_W = Eigen::Vector2d(w.ax_mps2, w.ay_mps2);
  }
  // Table 6.2's formation error: integral of sum_i e_i,form^2 (over the
  // vehicles the law flies: a retired vehicle's is 0).
  swarm_.formation_error += formation_.circle_out.e_form.squaredNorm() * dt;
  for (size_t i = 0; i < N; ++i)  // (6.11) of the vehicles the law flies
    if (!changed || changed->active.size() != N || changed->active[i])
      swarm_.phase_tracking_error += formation_.circle_out.e_track[i] * formation_.circle_out.e_track[i] * dt;
}

// The hover PD's gains, acting in the frame the tilts act in.
static vehicles::HoverPdGains HoverGains(const PhysicsSpec& physics) {
  vehicles::HoverPdGains k;
  k.heading_frame = physics.tilts_in_heading_frame();
  return k;
}

// Every flying vehicle's inner loop (or the hover PD), mixed into rotor
// thrust commands, at the controller rate.
void Simulation::control(internal::StageTimer& timer) {
  if (!controller_rate_.due(step_)) return;
  const double t = time_s();
  for (auto& v : vehicles_) {
    const VehicleModel& m = v->model;
    VehicleState& s = v->state;
    if (s.crashed) continue;
    s.law_good = false;  // the law's state changes now: the watchdog checks it again
    if (s.external.level != ActionLevel::kBuiltin && external_control(*v, t)) continue;  // external.cpp
    vehicles::Vec4 U =
        m.loop ? vehicles::UpdateInnerLoop(*m.loop, s.loop, s.meas, s.cmd, s.cmd_motion.v_W, t, s.cmd_motion.a_W)
               : vehicles::HoverPd(m.rotors, HoverGains(spec_.physics), s.meas, s.cmd.head<3>(), s.cmd[3]);
    // A fault-tolerant loop's detector (takeover: estimate, vehicles/ftc.h)
    // decided at this sample that a rotor is lost: the loop takes over for
    // that rotor and flies this sample already; an "ftc" event says what it read.
    if (m.loop && s.loop.ftc_detect.rotor >= 0 && std::isnan(s.loop.ftc.t_engaged_s)) {
      const vehicles::FtcDetector& d = s.loop.ftc_detect;
      vehicles::Vec4 lambda = vehicles::Vec4::Ones();
      lambda[d.rotor] = 0.0;
      const std::string took = vehicles::EngageFtc(*m.loop, s.loop, lambda, m.aero ? &m.aero_c : nullptr, t);
      char buf[160];
      std::snprintf(buf, sizeof buf, "; rotor %d estimated lost: lambda_hat [%.2f %.2f %.2f %.2f] under 1/(T/W) %.2f",
                    d.rotor + 1, d.lambda_hat[0], d.lambda_hat[1], d.lambda_hat[2], d.lambda_hat[3],
                    1.0 / m.rotors.params.thrust_to_weight);
      events_.push_back(Event{t, m.spec->name, "ftc", took + buf});
      if (s.loop.ftc_model) U = vehicles::UpdateInnerLoop(*m.loop, s.loop, s.meas, s.cmd, s.cmd_motion.v_W, t);
    }
    timer.lap(&StepProfile::inner_law_s);
    timer.count(&StepProfile::law_updates);
    s.control_U = U;
    if (U.allFinite()) {
      s.command_N = vehicles::Mix(m.rotors, U);
    } else if (!s.fault_reported) {
      // A law that diverged must not poison the physics: the motors hold
      // the last finite command, the fault is an event, and the watchdog
      // stops the run at this step (control_output, watchdog.h).
      s.fault_reported = true;
      events_.push_back(
          Event{t, m.spec->name, "controller_fault", "non-finite control output; holding the last command"});
    }
    timer.lap(&StepProfile::mixer_trace_s);
  }
}

// Every vehicle's trace sample, at the controller rate (metrics and plots).
void Simulation::record_traces() {
  if (!controller_rate_.due(step_)) return;
  const double t = time_s();
  for (size_t i = 0; i < vehicles_.size(); ++i) {
    Vehicle& v = *vehicles_[i];
    const VehicleModel& m = v.model;
    VehicleState& s = v.state;
    const engine::BodyState& st = v.body_state();
    TraceSample ts;
    ts.t = t;
    ts.p = st.p_WB;
    ts.rpy = vehicles::EulerZYX(st.q_WB);
    ts.cmd = s.cmd;
    ts.U = vehicles::Unmix(m.rotors, s.command_N);
    const double Tmax = m.rotors.max_thrust_N;
    ts.saturated = !s.crashed && (s.command_N.minCoeff() <= 1e-9 || s.command_N.maxCoeff() >= Tmax - 1e-9);
    ts.lambda = s.rotors.lambda;
    ts.lambda_hat = m.loop ? vehicles::CollectiveHealthEstimate(*m.loop, s.loop) : 1.0;
    s.trace.push_back(ts);
    // The health monitor (key health; formation/health.h) reads the same
    // estimate at the same rate, and the tracking error from the measured
    // position (what the vehicle knows); each change of its decision is an event.
    if (spec_.health.enabled) {
      const formation::HealthConfig& hc = spec_.health.monitor;
      s.track_error_m = (s.meas.p_W - s.cmd.head<3>()).norm();
      if (const auto d = formation::UpdateHealth(hc, s.health, t, ts.lambda_hat, s.track_error_m)) {
        VehicleMetrics& vm = metrics_[i];
        if (d->degraded) {
          ++vm.degraded_decisions;
          if (std::isnan(vm.first_degraded_s)) vm.first_degraded_s = t;
          if (!s.failure_reported)
            ++vm.false_detections;
          else if (std::isnan(vm.detection_delay_s))
            vm.detection_delay_s = t - s.failure_time_s;
        }
        char buf[200];
        if (d->degraded && d->by_track_error)
          std::snprintf(buf, sizeof buf,
                        "degraded: tracking error %.3f m, over %g m since t = %.2f s (lambda_hat %.4f)",
                        d->track_error_m, hc.track_error_above_m, d->since_s, d->lambda_hat);
        else if (d->degraded)
          std::snprintf(buf, sizeof buf, "degraded: lambda_hat %.4f, below %g since t = %.2f s", d->lambda_hat,
                        hc.degraded_below, d->since_s);
        else if (std::isfinite(hc.track_error_above_m))
          std::snprintf(buf, sizeof buf,
                        "healthy again: lambda_hat %.4f above %g and tracking error %.3f m under %g m since t = %.2f s",
                        d->lambda_hat, hc.healthy_above, d->track_error_m, hc.track_error_healthy_m, d->since_s);
        else
          std::snprintf(buf, sizeof buf, "healthy again: lambda_hat %.4f, above %g since t = %.2f s", d->lambda_hat,
                        hc.healthy_above, d->since_s);
        events_.push_back(Event{t, m.spec->name, "health", buf});
      }
    }
  }
}

}  // namespace raven::worlds
