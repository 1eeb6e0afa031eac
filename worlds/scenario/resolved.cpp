// ResolvedScenarioYaml: a WorldSpec written back as a scenario file with
// every key the parser reads, at the value the parse gave it. Sections in
// the order of docs/REFERENCE.md; each key the one its parser reads
// (parse_world.cpp, parse_vehicles.cpp, parse_mission.cpp).
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "worlds/scenario/scenario.h"

namespace raven::worlds {
namespace {

std::string Number(double v) { return ShortestNumber(v); }
std::string Bool(bool b) { return b ? "true" : "false"; }

// A plain scalar when it cannot be read as anything but that string, else
// double-quoted with escapes.
std::string Str(const std::string& s) {
  static const char* kWords[] = {"true", "false", "yes", "no", "on", "off", "null", "~", "y", "n"};
  bool plain = !s.empty();
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.' || c == '/' || c == ':'))
      plain = false;
  if (plain && (std::isdigit(static_cast<unsigned char>(s[0])) || s[0] == '-' || s[0] == '.' || s[0] == ':'))
    plain = false;
  if (plain && s.back() == ':') plain = false;
  for (const char* w : kWords) {
    std::string lower;
    for (char c : s) lower += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (lower == w) plain = false;
  }
  if (plain) return s;
  std::string out = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c < 0x20) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02x", c);
      out += hex;
    } else {
      out += static_cast<char>(c);
    }
  }
  return out + "\"";
}

template <typename Vec>
std::string List(const Vec& v) {
  std::string s = "[";
  for (Eigen::Index k = 0; k < v.size(); ++k) s += (k ? ", " : "") + Number(v[k]);
  return s + "]";
}

// Lines at an indent, "key: value".
class Writer {
 public:
  void key(int indent, const std::string& k, const std::string& v) { line(indent, k + ": " + v); }
  void section(int indent, const std::string& k) { line(indent, k + ":"); }
  void comment(int indent, const std::string& c) { line(indent, "# " + c); }
  // "- " opening a list entry at `indent`; its keys then go at indent + 2.
  void item(int indent, const std::string& k, const std::string& v) { line(indent, "- " + k + ": " + v); }
  std::string str() const { return out_.str(); }

 private:
  void line(int indent, const std::string& text) { out_ << std::string(indent, ' ') << text << '\n'; }
  std::ostringstream out_;
};

void WriteWorld(Writer& y, const WorldSpec& w) {
  y.key(0, "name", Str(w.name));
  y.key(0, "duration", Number(w.duration_s));
  y.key(0, "dt", Number(w.dt_s));
  y.key(0, "seed", std::to_string(w.seed));
  y.key(0, "gravity", Number(w.physics.gravity_mps2));
  y.key(0, "delay", Number(w.loop_delay.delay_s));
  y.key(0, "design_delay", Number(DesignDelay(w)));
  y.key(0, "dynamics", vehicles::DynamicsName(w.physics.dynamics));
  y.section(0, "linear");
  y.key(2, "frame", w.physics.linear_heading_frame ? "heading" : "world");
  y.section(0, "actuators");
  y.key(2, "saturation", Bool(w.physics.actuators.saturation));
  y.key(2, "motor_lag", Bool(w.physics.actuators.motor_lag));
  if (w.camera.empty())
    y.comment(0, "camera: birdseye (the default view of videos)");
  else
    y.key(0, "camera", Str(w.camera));
  y.section(0, "room");
  y.key(2, "size", List(w.room.size_m));
  y.key(2, "walls", Bool(w.room.walls));
  y.section(0, "rates");
  y.key(2, "sensor", Number(w.rates.sensor_hz));
  y.key(2, "controller", Number(w.rates.controller_hz));
  y.key(2, "log", Number(w.rates.log_hz));
  y.key(2, "collision", Number(w.rates.collision_hz));
  y.section(0, "noise");
  y.key(2, "position", Number(w.noise.position.sigma));
  y.key(2, "attitude", Number(w.noise.attitude.sigma));
  y.key(2, "velocity", Number(w.noise.velocity.sigma));
  y.key(2, "rate", Number(w.noise.rate.sigma));
  y.key(2, "position_bias", Number(w.noise.position.bias));
  y.key(2, "attitude_bias", Number(w.noise.attitude.bias));
  y.section(0, "crash");
  y.key(2, "speed", Number(w.crash.speed_mps));
  y.key(2, "tilt", Number(w.crash.tilt_deg));
  if (w.obstacles.empty())
    y.key(0, "obstacles", "[]");
  else
    y.section(0, "obstacles");
  for (const ObstacleSpec& o : w.obstacles) {
    y.item(2, "name", Str(o.name));
    y.key(4, "type", Str(o.type));
    y.key(4, "position", List(o.position_m));
    if (o.type == "pillar") {
      y.key(4, "radius", Number(o.radius_m));
      y.key(4, "height", Number(o.height_m));
    } else {
      y.key(4, "size", List(o.size_m));
    }
  }
}

const char* BiasName(formation::BiasSource b) {
  switch (b) {
    case formation::BiasSource::kRelativeOffsets:
      return "relative_offsets";
    case formation::BiasSource::kFormationErrors:
      return "formation_errors";
    case formation::BiasSource::kSlotOffsets:
      return "slot_offsets";
  }
  return "relative_offsets";
}

void WriteFormation(Writer& y, const FormationSpec& f) {
  if (!f.enabled) {
    y.comment(0, "formation: none (the vehicles fly their own commands)");
    return;
  }
  const formation::CircleConfig& c = f.circle;
  y.section(0, "formation");
  y.key(2, "type", "circle");
  y.key(2, "vehicles", std::to_string(c.N));
  y.key(2, "radius", Number(c.radius_m));
  y.key(2, "height", Number(c.height_m));
  y.key(2, "omega", Number(c.omega_radps));
  y.key(2, "adaptive", Bool(c.adaptive));
  y.key(2, "alpha", Number(c.alpha));
  y.key(2, "beta", Number(c.beta));
  y.key(2, "theta_max", Number(c.theta_max_rad));
  y.key(2, "start", Number(f.start_s));
  y.key(2, "ramp", Number(f.ramp_s));
  y.key(2, "bias", BiasName(c.bias_source));
  y.key(2, "bias_rate", Number(c.bias_rate_radps));
  y.key(2, "bias_velocity", Bool(c.bias_velocity));
  y.key(2, "bias_self", Bool(c.bias_self));
  const formation::CommConfig& m = f.comm;
  y.section(2, "communication");
  y.key(4, "graph", formation::CommGraphName(m.graph));
  if (m.graph == formation::CommGraph::kRange) y.key(4, "range", Number(m.range_m));
  y.key(4, "delay", Number(m.delay_s));
  y.key(4, "drop", Number(m.drop_rate));
  y.key(4, "consensus", m.eta_consensus ? "min" : "none");
  y.key(4, "forget", Number(m.forget_s));
}

// Every inner-loop key of a controller section or a tuning.<law> section.
void WriteInnerKeys(Writer& y, int in, const vehicles::InnerLoopConfig& c) {
  y.key(in, "gain_rule", Bool(c.gain_rule));
  y.key(in, "gain_scale", Number(c.gain_scale));
  if (c.gamma.size()) y.key(in, "gamma", List(c.gamma));
  y.key(in, "gamma_Lambda", Number(c.gamma_Lambda));
  y.key(in, "gamma_c", Number(c.gamma_c));
  y.key(in, "lambda_f", Number(c.lambda_f));
  y.key(in, "theta_max", Number(c.theta_max));
  y.key(in, "dead_zone", Str(c.dead_zone));
  y.key(in, "dead_zone_margin", Number(c.dead_zone_margin));
  y.key(in, "dead_zone_sigmas", Number(c.dead_zone_sigmas));
  y.key(in, "cmrac_form", Str(c.cmrac_form));
  y.key(in, "reference_model", Str(c.reference_model));
  y.key(in, "calibration", Number(c.calibration_s));
  y.key(in, "known_delay", Bool(c.known_delay));
  y.key(in, "predictor", Bool(c.predictor));
  y.key(in, "command_velocity", Bool(c.feed_forward.velocity));
  y.key(in, "acceleration_feed_forward", Bool(c.feed_forward.acceleration));
  y.key(in, "lambda_bar", Number(c.lambda_bar));
  y.key(in, "r_max", Number(c.r_max));
  y.key(in, "v_max", c.v_max < 0 ? std::string("auto") : Number(c.v_max));
  if (c.Q.size()) y.key(in, "Q", List(c.Q));
  if (c.R.size()) y.key(in, "R", List(c.R));
}

void WriteController(Writer& y, const ControllerSpec& c, const std::vector<std::string>& notes) {
  y.section(4, "controller");
  y.key(6, "type", Str(c.type));
  y.key(6, "target", List(c.target_m));
  y.key(6, "yaw", Number(c.target_yaw_rad));
  if (c.type == "ftc") {  // the fault-tolerant loop's own section (vehicles/ftc.h)
    const vehicles::FtcConfig& f = c.inner.ftc;
    y.section(6, "ftc");
    y.key(8, "before", Str(f.before));
    y.key(8, "takeover", Str(f.takeover));
    if (std::isfinite(f.land_after_s)) y.key(8, "land_after", Number(f.land_after_s));
    y.key(8, "land_rate", Number(f.land_rate_mps));
    y.key(8, "reserve", Number(f.reserve));
  }
  if (c.commands.empty())
    y.key(6, "commands", "[]");
  else
    y.section(6, "commands");
  for (const CommandStep& s : c.commands) {
    y.item(8, "time", Number(s.time_s));
    y.key(10, "ramp", Number(s.ramp_s));
    y.key(10, "position", List(s.position_m));
    y.key(10, "yaw", Number(s.yaw_rad));
  }
  for (const std::string& n : notes) y.comment(6, n);
  WriteInnerKeys(y, 6, c.base);
  if (c.tuning.empty()) return;
  y.comment(6, "each law's gains when it flies: the keys above with its tuning over them");
  y.section(6, "tuning");
  for (const auto& [law, cfg] : c.tuning) {
    y.section(8, law);
    WriteInnerKeys(y, 10, cfg);
  }
}

void WriteVehicles(Writer& y, const WorldSpec& w, const std::vector<std::vector<std::string>>& notes) {
  y.section(0, "vehicles");
  for (size_t i = 0; i < w.vehicles.size(); ++i) {
    const VehicleSpec& v = w.vehicles[i];
    const vehicles::QuadrotorParams& p = v.params;
    y.item(2, "name", Str(v.name));
    y.key(4, "params", Str(p.name));
    y.key(4, "mass", Number(p.mass_kg));
    y.key(4, "Ixx", Number(p.Ixx_kgm2));
    y.key(4, "Iyy", Number(p.Iyy_kgm2));
    y.key(4, "Izz", Number(p.Izz_kgm2));
    y.key(4, "arm", Number(p.arm_m));
    y.key(4, "rotor_radius", Number(p.rotor_radius_m));
    y.key(4, "thrust_to_weight", Number(p.thrust_to_weight));
    y.key(4, "drag_torque_ratio", Number(p.drag_torque_ratio_m));
    y.key(4, "rotor_inertia", Number(p.rotor_inertia_kgm2));
    y.key(4, "motor_tau", Number(p.motor_tau_s));
    y.key(4, "hover_rotor_speed", Number(p.hover_rotor_speed_radps));
    y.key(4, "body_height", Number(p.body_height_m));
    y.key(4, "onboard_rate_gain", Number(p.onboard_rate_gain));
    y.key(4, "onboard_yaw_rate_gain", Number(p.onboard_yaw_rate_gain));
    y.key(4, "onboard_attitude_gain", Number(p.onboard_attitude_gain));
    y.key(4, "position", List(v.position_m));
    y.key(4, "yaw", Number(v.yaw_rad));
    WriteController(y, v.controller, i < notes.size() ? notes[i] : std::vector<std::string>{});
  }
}

void WriteFailures(Writer& y, const WorldSpec& w) {
  if (w.failures.empty())
    y.key(0, "failures", "[]");
  else
    y.section(0, "failures");
  for (const vehicles::FailureSpec& f : w.failures) {
    y.item(2, "vehicle", std::to_string(f.vehicle));
    y.key(4, "rotor", f.rotor < 0 ? "all" : std::to_string(f.rotor + 1));
    y.key(4, "lambda", Number(f.lambda));
    y.comment(4, "loss " + Number(1.0 - f.lambda) + " (the fraction lost, 1 - lambda)");
    if (std::isnan(f.phase_rad))
      y.key(4, "time", Number(f.time_s));
    else
      y.key(4, "phase", Number(f.phase_rad));
    y.key(4, "ramp", Number(f.ramp_s));
    if (f.period_s > 0) {
      y.section(4, "intermittent");
      y.key(6, "period", Number(f.period_s));
      y.key(6, "on", Number(f.on_s));
    }
  }
  if (w.inject.empty()) return;
  y.section(0, "inject");
  for (const InjectSpec& s : w.inject) {
    y.item(2, "vehicle", std::to_string(s.vehicle));
    y.key(4, "time", Number(s.time_s));
    y.key(4, "into", Str(s.into));
  }
}

void WriteRest(Writer& y, const WorldSpec& w) {
  y.section(0, "propwash");
  y.key(2, "enabled", Bool(w.propwash.enabled));
  y.key(2, "spreading_rate", Number(w.propwash.spreading_rate));
  y.key(2, "cutoff_widths", Number(w.propwash.cutoff_widths));
  y.key(2, "disk_samples", std::to_string(w.propwash.disk_samples));
  y.section(0, "collisions");
  y.key(2, "dynamics", Bool(w.physics.collisions.dynamics));
  if (w.health.enabled) {
    const formation::HealthConfig& h = w.health.monitor;
    y.section(0, "health");
    y.key(2, "degraded_below", Number(h.degraded_below));
    y.key(2, "healthy_above", Number(h.healthy_above));
    y.key(2, "dwell", Number(h.dwell_s));
    y.key(2, "clear_dwell", Number(h.clear_dwell_s));
    if (std::isfinite(h.track_error_above_m)) {
      y.key(2, "track_error_above", Number(h.track_error_above_m));
      y.key(2, "track_error_healthy", Number(h.track_error_healthy_m));
    }
  } else {
    y.comment(0, "health: off (no monitor)");
  }
  const formation::MissionConfig& m = w.mission.manager;
  y.section(0, "mission");
  y.key(2, "policy", formation::MissionPolicyName(m.policy));
  y.key(2, "widen_gap", Number(m.widen_gap));
  y.key(2, "widen_radius", Number(m.widen_radius_m));
  y.key(2, "respace", Number(m.respace_s));
  y.key(2, "slow_rate", Number(m.slow_rate));
  y.key(2, "track_ok", Number(m.track_ok_m));
  y.key(2, "resume_dwell", Number(m.resume_dwell_s));
  y.key(2, "land_offset", Number(m.land_offset_m));
  y.key(2, "land_speed", Number(m.land_speed_mps));
  y.key(2, "land_height", Number(m.land_height_m));
  y.key(2, "ramp", Number(m.ramp_s));
  y.section(0, "outputs");
  y.key(2, "timeseries", Bool(w.outputs.timeseries));
  y.key(2, "summary", Bool(w.outputs.summary));
  y.key(2, "adaptive", Bool(w.outputs.adaptive));
}

}  // namespace

// yaml-cpp reads numbers with the C++ stream, which rounds correctly.
std::string ShortestNumber(double v) {
  char buf[40];
  if (v == std::floor(v) && std::abs(v) < 1e15) {  // a whole number as one: 30, not 3e+01
    std::snprintf(buf, sizeof buf, "%.0f", v);
    return buf;
  }
  for (int digits = 1; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

std::string ResolvedScenarioYaml(const WorldSpec& w, const std::vector<std::vector<std::string>>& notes) {
  Writer y;
  y.comment(0, "The scenario " + w.origin.source + (w.origin.overrides.empty() ? "" : " with its --set overrides") +
                   ", resolved: every key at its effective value.");
  for (const std::string& o : w.origin.overrides) y.comment(0, "  --set " + o);
  WriteWorld(y, w);
  WriteFormation(y, w.formation);
  WriteVehicles(y, w, notes);
  WriteFailures(y, w);
  WriteRest(y, w);
  return y.str();
}

}  // namespace raven::worlds
