// The vehicles list: each vehicle's parameters, initial pose and controller
// (its law, target, command steps and per-law tuning).
#include <algorithm>
#include <stdexcept>

#include "worlds/scenario/internal/sections.h"

namespace raven::worlds::scenario_internal {
namespace {

const std::vector<std::string> kParamKeys = {"mass",
                                             "Ixx",
                                             "Iyy",
                                             "Izz",
                                             "arm",
                                             "rotor_radius",
                                             "thrust_to_weight",
                                             "drag_torque_ratio",
                                             "rotor_inertia",
                                             "motor_tau",
                                             "hover_rotor_speed",
                                             "body_height",
                                             "onboard_rate_gain",
                                             "onboard_yaw_rate_gain",
                                             "onboard_attitude_gain"};

const std::vector<std::string> kInnerKeys = {"gain_rule",
                                             "gain_scale",
                                             "gamma",
                                             "gamma_Lambda",
                                             "gamma_c",
                                             "lambda_f",
                                             "theta_max",
                                             "dead_zone",
                                             "dead_zone_margin",
                                             "dead_zone_sigmas",
                                             "cmrac_form",
                                             "reference_model",
                                             "calibration",
                                             "known_delay",
                                             "predictor",
                                             "command_velocity",
                                             "acceleration_feed_forward",
                                             "lambda_bar",
                                             "r_max",
                                             "v_max",
                                             "Q",
                                             "R"};

const std::vector<std::string> kControllerTypes = {"hover_pd", "baseline", "mrac", "cmrac", "apc",
                                                   "bgf",      "capc",     "tdr",  "ftc"};

// controller.ftc: the fault-tolerant loop's takeover and landing (vehicles/ftc.h).
void ParseFtc(const Field& f, vehicles::FtcConfig& c) {
  f.only_keys({"before", "takeover", "land_after", "land_rate", "reserve"});
  c.before = f["before"].string(c.before);
  if (c.before == "ftc" || c.before == "hover_pd" ||
      std::find(kControllerTypes.begin(), kControllerTypes.end(), c.before) == kControllerTypes.end())
    f["before"].fail("unknown inner loop '" + c.before + "' (known: baseline, mrac, cmrac, apc, bgf, capc, tdr)");
  c.takeover = f["takeover"].string(c.takeover);
  if (c.takeover != "known" && c.takeover != "estimate")
    f["takeover"].fail("unknown takeover '" + c.takeover + "' (known: known, estimate)");
  if (f["land_after"].present()) c.land_after_s = f["land_after"].number(0.0, 0.0, 1e6, "s");
  c.land_rate_mps = f["land_rate"].number(c.land_rate_mps, 0.01, 2.0, "m/s");
  c.reserve = f["reserve"].number(c.reserve, 0.0, 0.9, "");
}

// Every parameter of a vehicle may be overridden by a key of its own.
void ParseParams(const Field& v, vehicles::QuadrotorParams& p) {
  p.mass_kg = v["mass"].number(p.mass_kg);
  p.Ixx_kgm2 = v["Ixx"].number(p.Ixx_kgm2);
  p.Iyy_kgm2 = v["Iyy"].number(p.Iyy_kgm2);
  p.Izz_kgm2 = v["Izz"].number(p.Izz_kgm2);
  p.arm_m = v["arm"].number(p.arm_m);
  p.rotor_radius_m = v["rotor_radius"].number(p.rotor_radius_m);
  p.thrust_to_weight = v["thrust_to_weight"].number(p.thrust_to_weight);
  p.drag_torque_ratio_m = v["drag_torque_ratio"].number(p.drag_torque_ratio_m);
  p.rotor_inertia_kgm2 = v["rotor_inertia"].number(p.rotor_inertia_kgm2);
  p.motor_tau_s = v["motor_tau"].number(p.motor_tau_s);
  p.hover_rotor_speed_radps = v["hover_rotor_speed"].number(p.hover_rotor_speed_radps);
  p.body_height_m = v["body_height"].number(p.body_height_m);
  p.onboard_rate_gain = v["onboard_rate_gain"].number(p.onboard_rate_gain);
  p.onboard_yaw_rate_gain = v["onboard_yaw_rate_gain"].number(p.onboard_yaw_rate_gain);
  p.onboard_attitude_gain = v["onboard_attitude_gain"].number(p.onboard_attitude_gain);
  const std::string bad = vehicles::Validate(p);
  if (!bad.empty()) {
    const std::string key = bad.substr(0, bad.find(':'));
    (v[key].present() ? v[key] : v).fail(v[key].present() ? bad.substr(bad.find(':') + 2) : bad);
  }
}

// The inner-loop gains, from a controller section or one of its tuning.<law>.
void ParseInnerKeys(const Field& c, vehicles::InnerLoopConfig& in) {
  in.gain_rule = c["gain_rule"].boolean(in.gain_rule);
  in.gain_scale = c["gain_scale"].number(in.gain_scale, 0.0, 1e6, "");
  if (c["gamma"].present()) in.gamma = c["gamma"].vector(Eigen::VectorXd(), 21);
  for (int k = 0; k < in.gamma.size(); ++k)
    if (in.gamma[k] < 0) c["gamma"].fail("adaptive gains must be >= 0");
  in.gamma_Lambda = c["gamma_Lambda"].number(in.gamma_Lambda, 0.0, 1e6, "");
  in.gamma_c = c["gamma_c"].number(in.gamma_c, 0.0, 1e6, "");
  in.lambda_f = c["lambda_f"].positive(in.lambda_f, "1/s");
  in.theta_max = c["theta_max"].number(in.theta_max, 0.0, 1e9, "");
  in.dead_zone_sigmas = c["dead_zone_sigmas"].number(in.dead_zone_sigmas, 0.0, 100.0, "");
  in.dead_zone_margin = c["dead_zone_margin"].number(in.dead_zone_margin, 1.0, 100.0, "");
  auto choice = [&c](const char* key, const std::string& def, const std::vector<std::string>& known) {
    const std::string v = c[key].string(def);
    if (std::find(known.begin(), known.end(), v) == known.end())
      c[key].fail("unknown value '" + v + "' (known: " + Join(known) + ")");
    return v;
  };
  in.dead_zone = choice("dead_zone", in.dead_zone, {"measured", "uniform"});
  in.cmrac_form = choice("cmrac_form", in.cmrac_form, {"ch5", "ch4"});
  in.reference_model = choice("reference_model", in.reference_model, {"auto", "delayed", "undelayed"});
  // Section 3.5 calibrates for seconds; the hover that sizes the dead-zones
  // (worlds/sim/hover_noise.cpp) flies it too, so it is bounded.
  in.calibration_s = c["calibration"].number(in.calibration_s, 0.0, 60.0, "s");
  in.known_delay = c["known_delay"].boolean(in.known_delay);
  in.predictor = c["predictor"].boolean(in.predictor);
  in.feed_forward.velocity = c["command_velocity"].boolean(in.feed_forward.velocity);
  in.feed_forward.acceleration = c["acceleration_feed_forward"].boolean(in.feed_forward.acceleration);
  in.lambda_bar = c["lambda_bar"].number(in.lambda_bar, 1e-3, 1.0, "");
  in.r_max = c["r_max"].positive(in.r_max, "m");
  // `auto` (the default): from the world's commands (CommandVelocityStep).
  if (c["v_max"].present() && c["v_max"].node().IsScalar() && c["v_max"].node().Scalar() == "auto")
    in.v_max = -1.0;
  else if (c["v_max"].present())
    in.v_max = c["v_max"].number(0.0, 0.0, 100.0, "m/s (or auto)");
  if (c["Q"].present()) in.Q = c["Q"].vector(Eigen::VectorXd(), 16);
  if (c["R"].present()) in.R = c["R"].vector(Eigen::VectorXd(), 4);
  for (int k = 0; k < in.Q.size(); ++k)
    if (in.Q[k] < 0) c["Q"].fail("LQR state weights must be >= 0");
  for (int k = 0; k < in.R.size(); ++k)
    if (!(in.R[k] > 0)) c["R"].fail("LQR input weights must be > 0");
}

// controller.commands: steps in time order, each yaw defaulting to the one before.
void ParseCommands(const Field& cmds, ControllerSpec& cs) {
  cmds.expect_sequence();
  for (size_t k = 0; k < cmds.size(); ++k) {
    const Field st = cmds.at(k);
    st.only_keys({"time", "position", "yaw", "ramp"});
    CommandStep step;
    step.time_s = st["time"].number(0.0, 0.0, 1e6, "s");
    step.ramp_s = st["ramp"].number(0.0, 0.0, 1e6, "s");
    if (!st["position"].present()) st.fail("position is required");
    step.position_m = st["position"].vector(cs.target_m, 3);
    step.yaw_rad =
        st["yaw"].number(cs.commands.empty() ? cs.target_yaw_rad : cs.commands.back().yaw_rad, -10.0, 10.0, "rad");
    if (!cs.commands.empty() && step.time_s < cs.commands.back().time_s)
      st["time"].fail("command steps must be in time order");
    cs.commands.push_back(step);
  }
}

// A vehicle's controller section; the target defaults to the initial pose.
void ParseController(const Field& v, VehicleSpec& s) {
  const Field c = v["controller"];
  std::vector<std::string> ckeys = {"type", "target", "yaw", "commands", "tuning", "ftc"};
  ckeys.insert(ckeys.end(), kInnerKeys.begin(), kInnerKeys.end());
  c.only_keys(ckeys);
  ControllerSpec& cs = s.controller;
  cs.type = c["type"].string(cs.type);
  if (std::find(kControllerTypes.begin(), kControllerTypes.end(), cs.type) == kControllerTypes.end())
    c["type"].fail("unknown controller '" + cs.type + "' (known: " + Join(kControllerTypes) + ")");
  cs.inner.law = cs.type;
  cs.where = c.present() ? c.where() : v.where();
  cs.target_set = c["target"].present();
  cs.target_m = c["target"].vector(s.position_m, 3);
  cs.target_yaw_rad = c["yaw"].number(s.yaw_rad, -10.0, 10.0, "rad");
  ParseCommands(c["commands"], cs);
  ParseInnerKeys(c, cs.inner);
  cs.base = cs.inner;
  // Per-law gains: controller.tuning.<law> applies when that law flies.
  const Field tuning = c["tuning"];
  // Every law's section is checked, not only the one flown now: `compare
  // --inner` and `sweep --set` fly the others from the same file, and
  // validate must accept exactly what they accept.
  tuning.only_keys(kControllerTypes);
  for (const std::string& law : kControllerTypes) {
    if (!tuning[law].present()) continue;
    tuning[law].only_keys(kInnerKeys);
    vehicles::InnerLoopConfig tuned = cs.base;
    ParseInnerKeys(tuning[law], tuned);
    cs.tuning[law] = tuned;
    if (law == cs.type) cs.inner = tuned;
  }
  if (c["ftc"].present() && cs.type != "ftc") c["ftc"].fail("only a controller of type ftc has an ftc section");
  vehicles::FtcConfig ftc;
  if (c["ftc"].present()) ParseFtc(c["ftc"], ftc);
  cs.inner.ftc = cs.base.ftc = ftc;
  for (auto& [law, tuned] : cs.tuning) tuned.ftc = ftc;
}

// Entry i of the vehicles list.
VehicleSpec ParseVehicle(const Field& v, size_t i) {
  if (!v.present() || !v.node().IsMap()) v.fail("expected a mapping of vehicle keys");
  std::vector<std::string> vkeys = {"name", "params", "position", "yaw", "controller"};
  vkeys.insert(vkeys.end(), kParamKeys.begin(), kParamKeys.end());
  v.only_keys(vkeys);
  VehicleSpec s;
  s.name = v["name"].string("q" + std::to_string(i + 1));
  const std::string set = v["params"].string("draganflyer");
  try {
    s.params = vehicles::BuiltinParams(set);
  } catch (const std::invalid_argument& e) {
    v["params"].fail(e.what());
  }
  ParseParams(v, s.params);
  s.position_m = v["position"].vector(s.position_m, 3);
  s.yaw_rad = v["yaw"].number(0.0, -10.0, 10.0, "rad");
  ParseController(v, s);
  return s;
}

// A vehicle whose rotors could make more thrust than the watchdog allows a
// rotor (vehicles::kMaxRotorThrustN) is refused here, naming the key that
// made it so: before, `mass: 1e6` validated and then faulted at step 1.
void CheckRotorThrust(const Field& root, const Field& v, const VehicleSpec& s, const WorldSpec& w) {
  const vehicles::QuadrotorParams& p = s.params;
  const double max_rotor_N = p.thrust_to_weight * p.mass_kg * w.physics.gravity_mps2 / 4.0;
  if (max_rotor_N <= vehicles::kMaxRotorThrustN) return;
  const char* keys[] = {"mass", "thrust_to_weight"};
  Field at = v["params"].present() ? v["params"] : root["gravity"].present() ? root["gravity"] : v;
  for (const char* k : keys)
    if (v[k].present()) {
      at = v[k];
      break;
    }
  at.fail("each rotor could make " + Num(max_rotor_N) + " N (thrust_to_weight " + Num(p.thrust_to_weight) + " x mass " +
          Num(p.mass_kg) + " kg x gravity " + Num(w.physics.gravity_mps2) + " m/s^2 / 4), more than the " +
          Num(vehicles::kMaxRotorThrustN) +
          " N a rotor may make (the watchdog's bound): Raven's vehicles are "
          "quadrotors of up to about a tonne");
}

}  // namespace

void ParseVehicles(const Field& root, WorldSpec& w) {
  const Field vehicles = root["vehicles"];
  vehicles.expect_sequence();
  if (w.formation.enabled && !vehicles.present()) {
    // One default vehicle per slot: PlaceOnFormationSlots fills them in.
  } else if (!vehicles.present() || vehicles.size() == 0) {
    root.fail("vehicles: at least one vehicle is needed");
  }
  for (size_t i = 0; i < vehicles.size(); ++i) {
    const Field v = vehicles.at(i);
    const VehicleSpec s = ParseVehicle(v, i);
    CheckVehicleName(v, s, w);
    CheckRotorThrust(root, v, s, w);
    w.vehicles.push_back(s);
  }
  w.listed_vehicles = static_cast<int>(w.vehicles.size());
}

}  // namespace raven::worlds::scenario_internal
