// What the vehicles do and what happens to them: the formation mission, the
// rotor failures, the watchdog's NaN injections, prop-wash, collisions and
// the output files.
#include <cmath>

#include "worlds/scenario/internal/sections.h"

namespace raven::worlds::scenario_internal {

namespace {

// formation.communication: all (default), ring, or a mapping
// {graph: all|ring|range, range: R, delay: s, drop: p}; {range: R} alone is
// the range graph.
void ParseCommunication(const Field& comm, formation::CommConfig& c) {
  if (!comm.present()) return;
  static const char* kRangeNeedsDistance = "range needs its distance: communication: {range: R} (metres)";
  auto graph_of = [](const Field& f, const std::string& name) {
    if (name == "all") return formation::CommGraph::kAll;
    if (name == "ring") return formation::CommGraph::kRing;
    if (name == "range") return formation::CommGraph::kRange;
    f.fail("unknown communication graph '" + name + "' (known: all, ring, range)");
  };
  if (!comm.node().IsMap()) {
    const std::string name = comm.string("all");
    c.graph = graph_of(comm, name);
    if (c.graph == formation::CommGraph::kRange) comm.fail(kRangeNeedsDistance);
    return;
  }
  comm.only_keys({"graph", "range", "delay", "drop", "consensus", "forget"});
  const Field range = comm["range"];
  c.graph = graph_of(comm["graph"], comm["graph"].string(range.present() ? "range" : "all"));
  if (c.graph == formation::CommGraph::kRange) {
    if (!range.present()) comm["graph"].fail(kRangeNeedsDistance);
    c.range_m = range.positive(1.0, "m");
  } else if (range.present()) {
    range.fail("a range only applies to graph: range");
  }
  c.delay_s = comm["delay"].number(0.0, 0.0, 10.0, "s");
  c.drop_rate = comm["drop"].number(0.0, 0.0, 0.99, "");
  // consensus: min (default): each vehicle's eta is the least it hears
  // (formation/communication.h); none: its own only.
  const std::string consensus = comm["consensus"].string("min");
  if (consensus != "min" && consensus != "none")
    comm["consensus"].fail("unknown consensus '" + consensus + "' (known: min, none)");
  c.eta_consensus = consensus == "min";
  // forget: a sender not heard from for this long (beyond the delay) is
  // no longer known (out of range, or its messages lost).
  c.forget_s = comm["forget"].positive(c.forget_s, "s");
  c.validate();  // the library's own check: cannot fail after the ones above
}

// A failure's size: `lambda`, what the rotor keeps, in [0, 1], or `loss`,
// what it loses, in [0, 1] (raven sweep's --loss): lambda = 1 - loss. 0 (a
// loss of 1) is the rotor's complete loss: it makes no thrust and no drag
// torque from then on. Both
// may be given if they agree; a --set of one replaces the file's other.
double FailureLambda(const Field& f) {
  const Field lam = f["lambda"], loss = f["loss"];
  if (!lam.present() && !loss.present())
    f.fail("lambda is required (remaining effectiveness in [0, 1]; or loss, the fraction lost, in [0, 1])");
  double lambda = NAN;
  if (lam.present()) {
    lambda = lam.number(1.0);
    if (!(lambda >= 0 && lambda <= 1))
      lam.fail("lambda must be in [0, 1] (0: the rotor lost), got " + lam.node().Scalar());
  }
  if (loss.present()) {
    const double l = loss.number(0.0);
    if (!(l >= 0 && l <= 1))
      loss.fail("loss must be in [0, 1] (0.75: a 75% loss, leaving lambda = 0.25; 1: the rotor lost), got " +
                loss.node().Scalar());
    if (!lam.present() || (loss.overridden() && !lam.overridden())) return 1.0 - l;
    if (lam.overridden() && !loss.overridden()) return lambda;
    if (std::abs(lambda - (1.0 - l)) > 1e-9)
      loss.fail("loss " + Num(l) + " and lambda " + Num(lambda) +
                " disagree: lambda is what the rotor keeps, loss what it "
                "loses (loss = 1 - lambda = " +
                Num(1.0 - lambda) + "); give one of them");
  }
  return lambda;
}

}  // namespace

void ParseFormation(const Field& form, WorldSpec& w) {
  form.only_keys({"type", "vehicles", "radius", "height", "omega", "adaptive", "alpha", "beta", "theta_max", "start",
                  "ramp", "bias", "bias_rate", "bias_velocity", "bias_self", "communication"});
  if (!form.present()) return;
  FormationSpec& fs = w.formation;
  fs.enabled = true;
  const std::string type = form["type"].string("circle");
  if (type != "circle") form["type"].fail("unknown formation '" + type + "' (known: circle)");
  formation::CircleConfig& c = fs.circle;
  c.N = static_cast<int>(form["vehicles"].integer(c.N, 2, 1024));
  c.radius_m = form["radius"].positive(c.radius_m, "m");
  c.height_m = form["height"].positive(c.height_m, "m");
  c.omega_radps = form["omega"].number(c.omega_radps, -10.0, 10.0, "rad/s");
  if (c.omega_radps == 0) form["omega"].fail("must not be 0");
  c.adaptive = form["adaptive"].boolean(c.adaptive);
  c.alpha = form["alpha"].positive(c.alpha, "1/rad^2");
  c.beta = form["beta"].positive(c.beta, "rad^2");
  c.theta_max_rad = form["theta_max"].number(c.theta_max_rad, 0.0, M_PI, "rad");
  // The bias's slew bound (formation/circle.h): by default twice the
  // formation's own rate, so that the bias can at most double or reverse a
  // slot's motion along the circle. The thesis's worlds never reach it (their
  // bias moves at most 0.66 rad/s against 0.8); it binds where the min-max
  // centre jumps. `bias_rate: 1e9` flies (6.13)-(6.14) as written.
  c.bias_rate_radps = form["bias_rate"].number(2.0 * std::abs(c.omega_radps), 1e-6, 1e9, "rad/s");
  // Two readings of (6.12), measured in worlds/SWARM.md ("Who the bias
  // moves"); the defaults fly it as printed.
  c.bias_velocity = form["bias_velocity"].boolean(c.bias_velocity);
  c.bias_self = form["bias_self"].boolean(c.bias_self);
  fs.start_s = form["start"].number(fs.start_s, 0.0, 1e6, "s");
  fs.ramp_s = form["ramp"].number(fs.ramp_s, 0.0, 1e6, "s");
  // What the bias (6.4) is the min-max centre of (formation/README.md):
  // relative_offsets (default): each vehicle's offset from its slot less the
  // formation's common offset, so that one vehicle off its slot moves the
  // others' commands toward it (the flight test of section 6.4) while a lag
  // every vehicle shares neither stalls nor drifts the formation;
  // formation_errors: the e_i,form of (6.10) literally (zero for one vehicle
  // off its slot); slot_offsets: the offsets themselves (a common lag feeds
  // back into the commands: the formation drifts off its schedule).
  const std::string bias = form["bias"].string("relative_offsets");
  if (bias == "relative_offsets")
    c.bias_source = formation::BiasSource::kRelativeOffsets;
  else if (bias == "formation_errors")
    c.bias_source = formation::BiasSource::kFormationErrors;
  else if (bias == "slot_offsets")
    c.bias_source = formation::BiasSource::kSlotOffsets;
  else
    form["bias"].fail("unknown bias source '" + bias + "' (known: relative_offsets, formation_errors, slot_offsets)");
  ParseCommunication(form["communication"], fs.comm);
  CheckFormationFits(form, w);
}

void PlaceOnFormationSlots(const Field& root, WorldSpec& w) {
  if (!w.formation.enabled) return;
  CheckFormationVehicleCount(root, w);
  const formation::CircleConfig& c = w.formation.circle;
  // Vehicles start hovering on their slots: th_i,0 = 2 pi i / N (6.9).
  VehicleSpec proto;
  if (!w.vehicles.empty()) proto = w.vehicles.front();
  for (int i = 0; i < c.N; ++i) {
    if (static_cast<int>(w.vehicles.size()) <= i) {
      VehicleSpec v = proto;
      v.name = proto.name == "q1" ? "q" + std::to_string(i + 1) : proto.name + "_" + std::to_string(i + 1);
      w.vehicles.push_back(v);
    }
    VehicleSpec& v = w.vehicles[i];
    const double th = 2.0 * M_PI * i / c.N;
    v.position_m = Eigen::Vector3d(c.radius_m * std::cos(th), c.radius_m * std::sin(th), c.height_m);
    v.yaw_rad = 0.0;
    v.controller.target_m = v.position_m;
    v.controller.target_yaw_rad = 0.0;
    // A formation vehicle flies an inner loop: hover_pd becomes the baseline.
    // It flies the gains parsed for hover_pd, not a tuning.baseline (which
    // the resolved scenario therefore leaves out).
    if (v.controller.type == "hover_pd") {
      v.controller.type = "baseline";
      v.controller.inner.law = "baseline";
      v.controller.base = v.controller.inner;
      v.controller.tuning.erase("baseline");
    }
  }
}

void ParseFailures(const Field& failures, WorldSpec& w) {
  failures.expect_sequence();
  for (size_t i = 0; failures.present() && i < failures.size(); ++i) {
    const Field f = failures.at(i);
    f.only_keys({"vehicle", "rotor", "lambda", "loss", "time", "phase", "ramp", "intermittent"});
    vehicles::FailureSpec s;
    s.vehicle = FindVehicle(f["vehicle"], w);
    const std::string rotor = f["rotor"].string("all");
    if (rotor == "all") {
      s.rotor = -1;
    } else {
      s.rotor = static_cast<int>(f["rotor"].integer(0, 1, 4)) - 1;  // scenario files count rotors from 1
    }
    s.lambda = FailureLambda(f);
    s.time_s = f["time"].number(0.0, 0.0, 1e6, "s");
    if (f["phase"].present()) {
      if (!w.formation.enabled) f["phase"].fail("a failure at a formation phase needs a formation");
      if (f["time"].present()) f["phase"].fail("give either time or phase, not both");
      s.phase_rad = f["phase"].number(0.0, -M_PI, M_PI, "rad");
    } else if (!f["time"].present()) {
      // Without an onset it would take effect at t = 0, before anything flies.
      f.fail("a failure needs its onset: time: T (s), or phase: theta_fail (rad) in a formation");
    }
    // Its profile: a ramp over `ramp` seconds, or on for `on` of every `period` seconds.
    s.ramp_s = f["ramp"].number(0.0, 0.0, 1e6, "s");
    if (f["intermittent"].present()) {
      const Field in = f["intermittent"];
      if (!in.node().IsMap()) in.fail("expected a mapping {period: P, on: T} (seconds)");
      in.only_keys({"period", "on"});
      if (!in["period"].present() || !in["on"].present()) in.fail("give both period and on (seconds)");
      s.period_s = in["period"].positive(0.0, "s");
      s.on_s = in["on"].number(0.0, 0.0, 1e6, "s");
      if (!(s.on_s > 0.0 && s.on_s < s.period_s))
        in["on"].fail("must be between 0 and the period (" + Num(s.period_s) + " s), exclusive, got " + Num(s.on_s));
    }
    w.failures.push_back(s);
    w.failure_time_where.push_back(f["time"].node().IsDefined() ? f["time"].where() : "");
  }
  CheckFailuresHoldYaw(failures, w);
}

void ParseInject(const Field& inject, WorldSpec& w) {
  inject.expect_sequence();
  for (size_t i = 0; i < inject.size(); ++i) {
    const Field f = inject.at(i);
    if (!f.present() || !f.node().IsMap()) f.fail("expected a mapping {vehicle, time, into}");
    f.only_keys({"vehicle", "time", "into"});
    InjectSpec s;
    s.vehicle = FindVehicle(f["vehicle"], w);
    s.time_s = f["time"].number(0.0, 0.0, 1e6, "s");
    s.into = f["into"].string("force");
    if (s.into != "force" && s.into != "controller" && s.into != "abort")
      f["into"].fail("unknown target '" + s.into + "' (known: force, controller, abort)");
    if (s.into == "controller" && w.vehicles[s.vehicle].controller.type == "hover_pd")
      f["into"].fail("vehicle '" + w.vehicles[s.vehicle].name + "' flies hover_pd, which has no adaptive law");
    w.inject.push_back(s);
  }
}

void ParsePropwash(const Field& pw, bool formation_enabled, vehicles::PropwashConfig& p) {
  pw.only_keys({"enabled", "spreading_rate", "cutoff_widths", "disk_samples"});
  p.enabled = pw["enabled"].boolean(formation_enabled);
  p.spreading_rate = pw["spreading_rate"].positive(p.spreading_rate, "");
  p.cutoff_widths = pw["cutoff_widths"].positive(p.cutoff_widths, "");
  p.disk_samples = static_cast<int>(pw["disk_samples"].integer(p.disk_samples, 1, 64));
}

void ParseCollisions(const Field& col, CollisionSpec& c) {
  col.only_keys({"dynamics"});
  c.dynamics = col["dynamics"].boolean(c.dynamics);
}

void ParseHealth(const Field& health, HealthSpec& h) {
  health.expect_map();
  health.only_keys(
      {"degraded_below", "healthy_above", "dwell", "clear_dwell", "track_error_above", "track_error_healthy"});
  h.enabled = health.present();
  formation::HealthConfig& m = h.monitor;
  const Field below = health["degraded_below"], above = health["healthy_above"];
  m.degraded_below = below.number(m.degraded_below, 0.0, 1.0, "");
  if (!(m.degraded_below > 0.0 && m.degraded_below < 1.0))
    below.fail("must be more than 0 and less than 1 (an estimate of the collective effectiveness), got " +
               Num(m.degraded_below));
  m.healthy_above = above.number(m.healthy_above, 0.0, 1.0, "");
  if (!(m.healthy_above > m.degraded_below))
    above.fail("must be above degraded_below (" + Num(m.degraded_below) +
               "): the band between them is the hysteresis, got " + Num(m.healthy_above));
  m.dwell_s = health["dwell"].number(m.dwell_s, 0.0, 3600.0, "s");
  m.clear_dwell_s = health["clear_dwell"].number(m.clear_dwell_s, 0.0, 3600.0, "s");
  // The tracking error as a second input (off when absent); the healthy
  // threshold defaults to half the degraded one.
  const Field te = health["track_error_above"], th = health["track_error_healthy"];
  if (th.present() && !te.present()) th.fail("needs track_error_above (the threshold it is the hysteresis of)");
  if (te.present()) {
    m.track_error_above_m = te.positive(0.3, "m");
    m.track_error_healthy_m = th.positive(0.5 * m.track_error_above_m, "m");
    if (!(m.track_error_healthy_m <= m.track_error_above_m))
      th.fail("must be at most track_error_above (" + Num(m.track_error_above_m) + " m), got " +
              Num(m.track_error_healthy_m));
  }
  m.validate();  // the library's own check: cannot fail after the ones above
}

void ParseMission(const Field& mission, WorldSpec& w) {
  mission.expect_map();
  mission.only_keys({"policy", "widen_gap", "widen_radius", "respace", "slow_rate", "track_ok", "resume_dwell",
                     "land_offset", "land_speed", "land_height", "ramp"});
  formation::MissionConfig& m = w.mission.manager;
  const Field policy = mission["policy"];
  const std::string name = policy.string("none");
  const auto p = formation::ParseMissionPolicy(name);
  if (!p) policy.fail("unknown policy '" + name + "' (known: none, widen, retire, slow)");
  m.policy = *p;
  m.widen_gap = mission["widen_gap"].number(m.widen_gap, 1.0, 100.0, "");
  if (!(m.widen_gap > 1.0)) mission["widen_gap"].fail("must be more than 1 (a healthy gap is 1)");
  m.widen_radius_m = mission["widen_radius"].number(m.widen_radius_m, 0.0, 100.0, "m");
  m.respace_s = mission["respace"].positive(m.respace_s, "s");
  m.slow_rate = mission["slow_rate"].number(m.slow_rate, 0.0, 1.0, "");
  if (!(m.slow_rate > 0.0 && m.slow_rate < 1.0))
    mission["slow_rate"].fail("must be more than 0 and less than 1 (a fraction of the formation's speed), got " +
                              Num(m.slow_rate));
  m.track_ok_m = mission["track_ok"].positive(m.track_ok_m, "m");
  m.resume_dwell_s = mission["resume_dwell"].number(m.resume_dwell_s, 0.0, 3600.0, "s");
  m.land_offset_m = mission["land_offset"].positive(m.land_offset_m, "m");
  m.land_speed_mps = mission["land_speed"].positive(m.land_speed_mps, "m/s");
  m.land_height_m = mission["land_height"].number(m.land_height_m, 0.0, 100.0, "m");
  m.ramp_s = mission["ramp"].number(m.ramp_s, 0.0, 3600.0, "s");
  m.validate();  // the library's own check: cannot fail after the ones above
  if (m.policy == formation::MissionPolicy::kNone) return;
  if (!w.formation.enabled) policy.fail("a mission policy acts on a formation; this scenario has none");
  if (!(m.land_height_m < w.formation.circle.height_m))
    mission["land_height"].fail("must be below the formation's height (" + Num(w.formation.circle.height_m) +
                                " m): the retired vehicle goes down to it, got " + Num(m.land_height_m));
  if (m.policy == formation::MissionPolicy::kWiden && m.widen_radius_m > 0.0) {
    const double R = w.formation.circle.radius_m + m.widen_radius_m;
    const double half = 0.5 * std::min(w.room.size_m.x(), w.room.size_m.y());
    if (R >= half)
      mission["widen_radius"].fail("a widened slot " + Num(R) + " m from the centre is outside the room (half " +
                                   Num(half) + " m)");
  }
  if (m.policy == formation::MissionPolicy::kRetire) {
    // The landing points lie land_offset outside the circle: inside the room.
    const double R = w.formation.circle.radius_m + m.land_offset_m;
    const double half = 0.5 * std::min(w.room.size_m.x(), w.room.size_m.y());
    if (R >= half)
      mission["land_offset"].fail("the landing points " + Num(R) + " m from the centre are outside the room (half " +
                                  Num(half) + " m)");
  }
  w.health.enabled = true;  // the decisions the policy acts on
}

void ParseOutputs(const Field& out, OutputsSpec& o) {
  out.only_keys({"timeseries", "summary", "adaptive"});
  o.timeseries = out["timeseries"].boolean(true);
  o.summary = out["summary"].boolean(true);
  o.adaptive = out["adaptive"].boolean(false);
}

}  // namespace raven::worlds::scenario_internal
