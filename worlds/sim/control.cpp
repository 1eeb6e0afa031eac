// Sense and control: the motion-capture measurements, each vehicle's
// command (its scenario's steps, or the formation's waypoint), and the
// inner loops that turn them into rotor thrust commands, at their rates.
#include <algorithm>

#include "worlds/sim/internal/vehicle.h"

namespace raven::worlds {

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

// Every vehicle's measurement, at the sensor rate.
void Simulation::sense() {
  if (!sensor_rate_.due(step_)) return;
  const double t = time_s();
  for (auto& v : vehicles_) v->meas = vehicles::Measure(world_.state(v->body), t, spec_.noise, v->noise_rng);
}

// Every vehicle's command now, at the controller rate: its own, then the
// formation's where a formation flies.
void Simulation::update_commands() {
  if (!controller_rate_.due(step_)) return;
  const double t = time_s();
  for (auto& v : vehicles_) v->cmd = CommandAt(v->spec->controller, t);
  outer_loop();
}

// The formation law (ch. 6): waypoints from the measured positions.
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

// Every flying vehicle's inner loop (or the hover PD), mixed into rotor
// thrust commands, at the controller rate.
void Simulation::control() {
  if (!controller_rate_.due(step_)) return;
  const double t = time_s();
  for (auto& v : vehicles_) {
    if (v->crashed) continue;
    const vehicles::Vec4 U =
        v->loop ? vehicles::UpdateInnerLoop(*v->loop, v->loop_state, v->meas, v->cmd, t)
                : vehicles::HoverPd(v->model, vehicles::HoverPdGains{}, v->meas, v->cmd.head<3>(), v->cmd[3]);
    if (profile_) ++profile_->law_updates;
    if (U.allFinite()) {
      v->command_N = vehicles::Mix(v->model, U);
    } else if (!v->fault_reported) {
      // A law that diverged must not poison the physics: the motors hold
      // the last finite command, and the fault is an event.
      v->fault_reported = true;
      events_.push_back(Event{t, v->spec->name, "controller_fault", "non-finite control output; holding the last command"});
    }
  }
}

// Every vehicle's trace sample, at the controller rate (metrics and plots).
void Simulation::record_traces() {
  if (!controller_rate_.due(step_)) return;
  const double t = time_s();
  for (auto& v : vehicles_) {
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

}  // namespace raven::worlds
