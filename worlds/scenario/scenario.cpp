#include "worlds/scenario/scenario.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/yaml.h>

#include "engine/delay_line.h"
#include "engine/schedule.h"

namespace raven::worlds {
namespace {

// Where the fields came from: the file, plus the paths that --set replaced.
struct Source {
  std::string file;
  std::set<std::string> overridden;
};

// A --set key as it appears in messages: cut short when very long, so the
// message keeps its ": error: " (found by the fuzzer).
std::string Clip(const std::string& s, size_t n = 80) { return s.size() > n ? s.substr(0, n) + "..." : s; }

std::string Num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string Join(const std::vector<std::string>& v) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + v[i];
  return s;
}

// A YAML node with its dotted path, so every error can name the field and
// its place in the file (or the --set that gave it).
class Field {
 public:
  Field(YAML::Node node, std::string path, const Source* src, YAML::Mark parent_mark)
      : node_(std::move(node)), path_(std::move(path)), src_(src), parent_mark_(parent_mark) {}

  const std::string& path() const { return path_; }
  bool present() const { return node_.IsDefined() && !node_.IsNull(); }
  const YAML::Node& node() const { return node_; }

  std::string where() const {
    for (std::string p = path_;; p = p.substr(0, p.rfind('.'))) {
      if (src_->overridden.count(p)) return "--set " + Clip(p);
      if (p.find('.') == std::string::npos) break;
    }
    const YAML::Mark m = present() ? node_.Mark() : parent_mark_;
    // A node without a place (an empty file's root) is at the file's start.
    if (m.line < 0) return src_->file + ":1:1";
    return src_->file + ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1);
  }
  [[noreturn]] void fail(const std::string& msg) const {
    throw ScenarioError(where() + ": error: " + (path_.empty() ? "" : path_ + ": ") + msg);
  }

  Field operator[](const std::string& key) const {
    const YAML::Node child = (present() && node_.IsMap()) ? node_[key] : YAML::Node(YAML::NodeType::Undefined);
    return Field(child, path_.empty() ? key : path_ + "." + key, src_, Mark());
  }
  Field at(size_t i) const {
    const YAML::Node child = (present() && node_.IsSequence()) ? node_[i] : YAML::Node(YAML::NodeType::Undefined);
    return Field(child, path_ + "." + std::to_string(i), src_, Mark());
  }
  size_t size() const { return present() ? node_.size() : 0; }

  void expect_map() const {
    if (present() && !node_.IsMap()) fail("expected a mapping of keys, got " + Describe());
  }
  void expect_sequence() const {
    if (present() && !node_.IsSequence()) fail("expected a list, got " + Describe());
  }
  // Fails on any key not in `known`, on a key given twice, and on a key
  // that is not a plain name (a list or a mapping used as a key).
  void only_keys(const std::vector<std::string>& known) const {
    expect_map();
    if (!present()) return;
    std::set<std::string> seen;
    for (const auto& kv : node_) {
      if (!kv.first.IsScalar()) {
        Field f(kv.first, path_, src_, Mark());
        f.fail("a key must be a plain name, not a list or a mapping");
      }
      const std::string key = kv.first.Scalar();
      if (!seen.insert(key).second) {
        Field f(kv.first, path_.empty() ? key : path_ + "." + key, src_, Mark());
        f.fail("duplicate key '" + key + "' (each key may appear once)");
      }
      bool ok = false;
      for (const auto& k : known) ok = ok || k == key;
      if (!ok) {
        Field f(kv.first, path_.empty() ? key : path_ + "." + key, src_, Mark());
        f.fail("unknown key '" + key + "' (known: " + Join(known) + ")");
      }
    }
  }

  double number(double def) const {
    if (!present()) return def;
    if (!node_.IsScalar()) fail("expected a number, got " + Describe());
    double v;
    try {
      v = node_.as<double>();
    } catch (const YAML::Exception&) {
      fail("expected a number, got '" + node_.Scalar() + "'");
    }
    if (!std::isfinite(v)) fail("expected a finite number, got '" + node_.Scalar() + "'");
    return v;
  }
  double number(double def, double lo, double hi, const char* unit) const {
    const double v = number(def);
    if (v < lo || v > hi) fail("value " + Fmt(v) + " out of range [" + Fmt(lo) + ", " + Fmt(hi) + "] " + unit);
    return v;
  }
  double positive(double def, const char* unit) const {
    const double v = number(def);
    if (!(v > 0)) fail("must be > 0 " + std::string(unit) + ", got " + Fmt(v));
    return v;
  }
  long long integer(long long def, long long lo, long long hi) const {
    if (!present()) return def;
    long long v;
    try {
      v = node_.as<long long>();
    } catch (const YAML::Exception&) {
      fail("expected an integer, got " + Describe());
    }
    if (v < lo || v > hi) fail("value " + std::to_string(v) + " out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return v;
  }
  bool boolean(bool def) const {
    if (!present()) return def;
    try {
      return node_.as<bool>();
    } catch (const YAML::Exception&) {
      fail("expected true or false, got " + Describe());
    }
  }
  std::string string(const std::string& def) const {
    if (!present()) return def;
    if (!node_.IsScalar()) fail("expected a string, got " + Describe());
    return node_.Scalar();
  }
  Eigen::VectorXd vector(const Eigen::VectorXd& def, int n) const {
    if (!present()) return def;
    if (!node_.IsSequence() || static_cast<int>(node_.size()) != n)
      fail("expected a list of " + std::to_string(n) + " numbers, got " + Describe());
    Eigen::VectorXd v(n);
    for (int i = 0; i < n; ++i) v[i] = at(i).number(0.0);
    return v;
  }

 private:
  YAML::Mark Mark() const { return present() ? node_.Mark() : parent_mark_; }
  static std::string Fmt(double v) {
    std::ostringstream s;
    s << v;
    return s.str();
  }
  std::string Describe() const {
    if (!present()) return "nothing";
    if (node_.IsSequence()) return "a list";
    if (node_.IsMap()) return "a mapping";
    return "'" + node_.Scalar() + "'";
  }

  YAML::Node node_;
  std::string path_;
  const Source* src_;
  YAML::Mark parent_mark_;
};

// --set key=value: replace (or add) the node at a dotted path.
void ApplyOverride(YAML::Node& root, const std::string& kv, Source& src) {
  const size_t eq = kv.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ScenarioError("--set " + Clip(kv) + ": error: expected key=value (for example --set duration=2)");
  const std::string path = kv.substr(0, eq);
  YAML::Node value;
  try {
    value = YAML::Load(kv.substr(eq + 1));
  } catch (const YAML::Exception& e) {
    throw ScenarioError("--set " + Clip(path) + ": error: cannot parse value: " + e.msg);
  }
  std::vector<std::string> parts;
  std::stringstream ss(path);
  for (std::string p; std::getline(ss, p, '.');) parts.push_back(p);
  for (const std::string& p : parts)
    if (p.empty()) throw ScenarioError("--set " + Clip(path) + ": error: empty key in the dotted path");
  if (parts.empty()) throw ScenarioError("--set " + Clip(path) + ": error: expected key=value");
  // yaml-cpp nodes are handles: walking with operator[] on copies edits root.
  std::vector<YAML::Node> chain{root};
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    YAML::Node cur = chain.back();
    const std::string& p = parts[i];
    if (cur.IsSequence()) {
      char* end = nullptr;
      const long idx = std::strtol(p.c_str(), &end, 10);
      if (*end || idx < 0 || idx >= static_cast<long>(cur.size()))
        throw ScenarioError("--set " + Clip(path) + ": error: '" + p + "' is not an index of the list (0.." +
                            std::to_string(static_cast<long>(cur.size()) - 1) + ")");
      chain.push_back(cur[idx]);
    } else if (cur.IsMap() || cur.IsNull() || !cur.IsDefined()) {
      if (!cur[p]) cur[p] = YAML::Node(YAML::NodeType::Map);
      chain.push_back(cur[p]);
    } else {
      throw ScenarioError("--set " + Clip(path) + ": error: '" + (i > 0 ? parts[i - 1] : std::string()) +
                          "' is a single value, it has no key '" + p + "'");
    }
  }
  YAML::Node parent = chain.back();
  const std::string& last = parts.back();
  if (parent.IsSequence()) {
    char* end = nullptr;
    const long idx = std::strtol(last.c_str(), &end, 10);
    if (*end || idx < 0 || idx >= static_cast<long>(parent.size()))
      throw ScenarioError("--set " + Clip(path) + ": error: '" + last + "' is not an index of the list");
    parent[idx] = value;
  } else if (parent.IsMap() || parent.IsNull() || !parent.IsDefined()) {
    parent[last] = value;
  } else {
    throw ScenarioError("--set " + Clip(path) + ": error: the parent of '" + last + "' is a single value, not a mapping");
  }
  src.overridden.insert(path);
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
  const std::string bad = vehicles::Validate(p);
  if (!bad.empty()) {
    const std::string key = bad.substr(0, bad.find(':'));
    (v[key].present() ? v[key] : v).fail(v[key].present() ? bad.substr(bad.find(':') + 2) : bad);
  }
}

const std::vector<std::string> kParamKeys = {"mass", "Ixx", "Iyy", "Izz", "arm", "rotor_radius",
                                             "thrust_to_weight", "drag_torque_ratio", "rotor_inertia",
                                             "motor_tau", "hover_rotor_speed", "body_height", "onboard_rate_gain",
                                             "onboard_yaw_rate_gain"};

const std::vector<std::string> kInnerKeys = {"gain_scale", "gamma", "gamma_Lambda", "gamma_c", "lambda_f", "theta_max",
                                             "dead_zone_sigmas", "calibration", "known_delay", "lambda_bar", "r_max",
                                             "Q", "R"};

// The inner-loop gains, from a controller section or one of its tuning.<law>.
void ParseInnerKeys(const Field& c, vehicles::InnerLoopConfig& in) {
    in.gain_scale = c["gain_scale"].number(in.gain_scale, 0.0, 1e6, "");
    if (c["gamma"].present()) in.gamma = c["gamma"].vector(Eigen::VectorXd(), 21);
    for (int k = 0; k < in.gamma.size(); ++k)
      if (in.gamma[k] < 0) c["gamma"].fail("adaptive gains must be >= 0");
    in.gamma_Lambda = c["gamma_Lambda"].number(in.gamma_Lambda, 0.0, 1e6, "");
    in.gamma_c = c["gamma_c"].number(in.gamma_c, 0.0, 1e6, "");
    in.lambda_f = c["lambda_f"].positive(in.lambda_f, "1/s");
    in.theta_max = c["theta_max"].number(in.theta_max, 0.0, 1e9, "");
    in.dead_zone_sigmas = c["dead_zone_sigmas"].number(in.dead_zone_sigmas, 0.0, 100.0, "");
    in.calibration_s = c["calibration"].number(in.calibration_s, 0.0, 1e4, "s");
    in.known_delay = c["known_delay"].boolean(in.known_delay);
    in.lambda_bar = c["lambda_bar"].number(in.lambda_bar, 1e-3, 1.0, "");
    in.r_max = c["r_max"].positive(in.r_max, "m");
    if (c["Q"].present()) in.Q = c["Q"].vector(Eigen::VectorXd(), 16);
    if (c["R"].present()) in.R = c["R"].vector(Eigen::VectorXd(), 4);
    for (int k = 0; k < in.Q.size(); ++k)
      if (in.Q[k] < 0) c["Q"].fail("LQR state weights must be >= 0");
    for (int k = 0; k < in.R.size(); ++k)
      if (!(in.R[k] > 0)) c["R"].fail("LQR input weights must be > 0");
}

WorldSpec Parse(const Field& root) {
  WorldSpec w;
  if (!root.present()) root.fail("the scenario is empty");
  root.only_keys({"name", "duration", "dt", "seed", "gravity", "delay", "design_delay", "room", "obstacles", "rates",
                  "noise", "crash", "vehicles", "failures", "formation", "propwash", "collisions", "outputs", "camera",
                  "inject"});
  w.name = root["name"].string("");
  w.camera = root["camera"].string("");
  if (!w.camera.empty() && w.camera != "birdseye" && w.camera != "perspective" && w.camera.rfind("follow:", 0) != 0)
    root["camera"].fail("unknown camera '" + w.camera + "' (known: birdseye, perspective, follow:NAME)");
  w.dt_s = root["dt"].number(w.dt_s, 1e-5, 0.01, "s");
  w.duration_s = root["duration"].number(w.duration_s, 0.0, 1e6, "s");
  w.seed = static_cast<uint64_t>(root["seed"].integer(1, 0, (1LL << 62)));
  w.gravity_mps2 = root["gravity"].number(w.gravity_mps2, 0.0, 100.0, "m/s^2");
  w.delay_s = root["delay"].number(w.delay_s, 0.0, 10.0, "s");
  if (engine::WholeSteps(w.delay_s, w.dt_s) < 0)
    root["delay"].fail("delay " + Num(w.delay_s) + " s is not a whole multiple of dt = " + Num(w.dt_s) + " s");
  // The controller's design delay when it differs from the true one (raven margin).
  if (root["design_delay"].present()) {
    w.design_delay_s = root["design_delay"].number(0.0, 0.0, 10.0, "s");
    if (engine::WholeSteps(w.design_delay_s, w.dt_s) < 0)
      root["design_delay"].fail("design_delay " + Num(w.design_delay_s) + " s is not a whole multiple of dt = " +
                                Num(w.dt_s) + " s");
  }

  const Field room = root["room"];
  room.only_keys({"size", "walls"});
  w.room.size_m = room["size"].vector(w.room.size_m, 3);
  for (int i = 0; i < 3; ++i)
    if (!(w.room.size_m[i] > 0)) room["size"].fail("every side must be > 0 m");
  w.room.walls = room["walls"].boolean(w.room.walls);

  const Field rates = root["rates"];
  rates.only_keys({"sensor", "controller", "log", "collision"});
  auto rate = [&](const char* key, double def) {
    const double hz = rates[key].positive(def, "Hz");
    if (engine::RateFromHz(hz, w.dt_s).period_steps < 0)
      rates[key].fail("rate " + Num(hz) + " Hz is not a whole divisor of the physics rate 1/dt = " +
                      Num(1.0 / w.dt_s) + " Hz");
    return hz;
  };
  w.rates.sensor_hz = rate("sensor", w.rates.sensor_hz);
  w.rates.controller_hz = rate("controller", w.rates.controller_hz);
  w.rates.log_hz = rate("log", w.rates.log_hz);
  w.rates.collision_hz = rate("collision", w.rates.collision_hz);

  const Field noise = root["noise"];
  noise.only_keys({"position", "attitude", "velocity", "rate", "position_bias", "attitude_bias"});
  w.noise.position.sigma = noise["position"].number(0.0, 0.0, 10.0, "m");
  w.noise.attitude.sigma = noise["attitude"].number(0.0, 0.0, 1.0, "rad");
  w.noise.velocity.sigma = noise["velocity"].number(0.0, 0.0, 10.0, "m/s");
  w.noise.rate.sigma = noise["rate"].number(0.0, 0.0, 10.0, "rad/s");
  w.noise.position.bias = noise["position_bias"].number(0.0, -10.0, 10.0, "m");
  w.noise.attitude.bias = noise["attitude_bias"].number(0.0, -1.0, 1.0, "rad");

  const Field crash = root["crash"];
  crash.only_keys({"speed", "tilt"});
  w.crash.speed_mps = crash["speed"].positive(w.crash.speed_mps, "m/s");
  w.crash.tilt_deg = crash["tilt"].number(w.crash.tilt_deg, 1.0, 180.0, "deg");

  const Field obstacles = root["obstacles"];
  obstacles.expect_sequence();
  for (size_t i = 0; obstacles.present() && i < obstacles.size(); ++i) {
    const Field o = obstacles.at(i);
    o.only_keys({"name", "type", "position", "radius", "height", "size"});
    ObstacleSpec s;
    s.type = o["type"].string(s.type);
    if (s.type != "pillar" && s.type != "box") o["type"].fail("unknown obstacle type '" + s.type + "' (known: pillar, box)");
    s.name = o["name"].string(s.type + std::to_string(i));
    s.position_m = o["position"].vector(s.position_m, 3);
    s.radius_m = o["radius"].positive(s.radius_m, "m");
    s.height_m = o["height"].positive(s.height_m, "m");
    s.size_m = o["size"].vector(s.size_m, 3);
    for (int k = 0; k < 3; ++k)
      if (!(s.size_m[k] > 0)) o["size"].fail("every side must be > 0 m");
    for (const auto& other : w.obstacles)
      if (other.name == s.name) o["name"].fail("duplicate obstacle name '" + s.name + "'");
    w.obstacles.push_back(s);
  }

  const Field form = root["formation"];
  form.only_keys({"type", "vehicles", "radius", "height", "omega", "adaptive", "alpha", "beta", "theta_max", "start",
                  "bias"});
  if (form.present()) {
    FormationSpec& fs = w.formation;
    fs.enabled = true;
    const std::string type = form["type"].string("circle");
    if (type != "circle") form["type"].fail("unknown formation '" + type + "' (known: circle)");
    formation::CircleConfig& c = fs.circle;
    c.N = static_cast<int>(form["vehicles"].integer(c.N, 2, 64));
    c.radius_m = form["radius"].positive(c.radius_m, "m");
    c.height_m = form["height"].positive(c.height_m, "m");
    c.omega_radps = form["omega"].number(c.omega_radps, -10.0, 10.0, "rad/s");
    if (c.omega_radps == 0) form["omega"].fail("must not be 0");
    c.adaptive = form["adaptive"].boolean(c.adaptive);
    c.alpha = form["alpha"].positive(c.alpha, "1/rad^2");
    c.beta = form["beta"].positive(c.beta, "rad^2");
    c.theta_max_rad = form["theta_max"].number(c.theta_max_rad, 0.0, M_PI, "rad");
    fs.start_s = form["start"].number(fs.start_s, 0.0, 1e6, "s");
    // The bias from the formation errors of (6.10), which are blind to a lag
    // common to all vehicles. The slot-offset variant would absorb the lag
    // every vehicle has behind a moving command and so hold the formation
    // still (seen here: nothing moves at the mission's start).
    c.bias_source = form["bias"].string("formation_errors") == "slot_offsets" ? formation::BiasSource::kSlotOffsets
                                                                             : formation::BiasSource::kFormationErrors;
    if (form["bias"].present() && form["bias"].string("") != "slot_offsets" && form["bias"].string("") != "formation_errors")
      form["bias"].fail("unknown bias source (known: formation_errors, slot_offsets)");
    for (const auto& o : w.obstacles) {
      const double clearance = c.radius_m - std::hypot(o.position_m.x(), o.position_m.y()) - o.radius_m -
                               vehicles::QuadrotorParams{}.half_span_m();
      if (o.type == "pillar" && clearance < 0)
        form["radius"].fail("radius " + Num(c.radius_m) + " m puts the vehicles inside pillar '" + o.name +
                            "' (needs at least " + Num(c.radius_m - clearance) + " m)");
    }
    if (c.height_m > w.room.size_m.z()) form["height"].fail("above the room's height");
  }

  const Field vehicles = root["vehicles"];
  vehicles.expect_sequence();
  if (w.formation.enabled && !vehicles.present()) {
    // One default vehicle per slot: the list below fills them in.
  } else if (!vehicles.present() || vehicles.size() == 0) {
    root.fail("vehicles: at least one vehicle is needed");
  }
  std::vector<std::string> vkeys = {"name", "params", "position", "yaw", "controller"};
  vkeys.insert(vkeys.end(), kParamKeys.begin(), kParamKeys.end());
  for (size_t i = 0; i < vehicles.size(); ++i) {
    const Field v = vehicles.at(i);
    if (!v.present() || !v.node().IsMap()) v.fail("expected a mapping of vehicle keys");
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
    const Field c = v["controller"];
    std::vector<std::string> ckeys = {"type", "target", "yaw", "commands", "tuning"};
    ckeys.insert(ckeys.end(), kInnerKeys.begin(), kInnerKeys.end());
    c.only_keys(ckeys);
    ControllerSpec& cs = s.controller;
    cs.type = c["type"].string(cs.type);
    static const std::vector<std::string> kTypes = {"hover_pd", "baseline", "mrac", "cmrac", "apc",
                                                    "bgf", "capc", "tdr"};
    if (std::find(kTypes.begin(), kTypes.end(), cs.type) == kTypes.end())
      c["type"].fail("unknown controller '" + cs.type + "' (known: " + Join(kTypes) + ")");
    cs.inner.law = cs.type;
    cs.where = c.present() ? c.where() : v.where();
    cs.target_set = c["target"].present();
    cs.target_m = c["target"].vector(s.position_m, 3);
    cs.target_yaw_rad = c["yaw"].number(s.yaw_rad, -10.0, 10.0, "rad");
    const Field cmds = c["commands"];
    cmds.expect_sequence();
    for (size_t k = 0; k < cmds.size(); ++k) {
      const Field st = cmds.at(k);
      st.only_keys({"time", "position", "yaw", "ramp"});
      CommandStep step;
      step.time_s = st["time"].number(0.0, 0.0, 1e6, "s");
      step.ramp_s = st["ramp"].number(0.0, 0.0, 1e6, "s");
      if (!st["position"].present()) st.fail("position is required");
      step.position_m = st["position"].vector(cs.target_m, 3);
      step.yaw_rad = st["yaw"].number(cs.commands.empty() ? cs.target_yaw_rad : cs.commands.back().yaw_rad, -10.0,
                                      10.0, "rad");
      if (!cs.commands.empty() && step.time_s < cs.commands.back().time_s)
        st["time"].fail("command steps must be in time order");
      cs.commands.push_back(step);
    }
    ParseInnerKeys(c, cs.inner);
    // Per-law gains: controller.tuning.<law> applies when that law flies.
    const Field tuning = c["tuning"];
    tuning.only_keys(kTypes);
    if (tuning[cs.type].present()) {
      tuning[cs.type].only_keys(kInnerKeys);
      ParseInnerKeys(tuning[cs.type], cs.inner);
    }
    for (const auto& other : w.vehicles)
      if (other.name == s.name) v["name"].fail("duplicate vehicle name '" + s.name + "'");
    for (const auto& o : w.obstacles)
      if (o.name == s.name) v["name"].fail("vehicle name '" + s.name + "' is already an obstacle's name");
    w.vehicles.push_back(s);
  }

  w.listed_vehicles = static_cast<int>(w.vehicles.size());
  if (w.formation.enabled) {
    const formation::CircleConfig& c = w.formation.circle;
    // One listed vehicle is the prototype of every slot; otherwise one per slot.
    if (vehicles.present() && w.vehicles.size() != 1 && static_cast<int>(w.vehicles.size()) != c.N)
      form["vehicles"].fail("the formation has " + std::to_string(c.N) + " slots but the scenario lists " +
                            std::to_string(w.vehicles.size()) + " vehicles (list one, as the prototype, or " +
                            std::to_string(c.N) + ")");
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
      if (v.controller.type == "hover_pd") {
        v.controller.type = "baseline";
        v.controller.inner.law = "baseline";
      }
    }
  }

  // A camera that follows a vehicle must name one (formation vehicles included).
  if (w.camera.rfind("follow:", 0) == 0) {
    const std::string who = w.camera.substr(7);
    bool found = false;
    for (const auto& v : w.vehicles) found = found || v.name == who;
    if (!found) root["camera"].fail("no vehicle '" + who + "' to follow");
  }

  const Field failures = root["failures"];
  failures.expect_sequence();
  for (size_t i = 0; failures.present() && i < failures.size(); ++i) {
    const Field f = failures.at(i);
    f.only_keys({"vehicle", "rotor", "lambda", "time", "phase"});
    vehicles::FailureSpec s;
    // The vehicle by index or by name.
    const Field fv = f["vehicle"];
    s.vehicle = -1;
    const std::string vname = fv.string("0");
    for (size_t k = 0; k < w.vehicles.size(); ++k)
      if (w.vehicles[k].name == vname || std::to_string(k) == vname) s.vehicle = static_cast<int>(k);
    if (s.vehicle < 0) fv.fail("no vehicle '" + vname + "' (give an index 0.." + std::to_string(w.vehicles.size() - 1) + " or a name)");
    const std::string rotor = f["rotor"].string("all");
    if (rotor == "all") {
      s.rotor = -1;
    } else {
      s.rotor = static_cast<int>(f["rotor"].integer(0, 1, 4)) - 1;  // scenario files count rotors from 1
    }
    s.lambda = f["lambda"].number(1.0);
    if (!(s.lambda > 0 && s.lambda <= 1)) f["lambda"].fail("lambda must be in (0, 1], got " + f["lambda"].node().Scalar());
    if (!f["lambda"].present()) f.fail("lambda is required (remaining effectiveness in (0, 1])");
    s.time_s = f["time"].number(0.0, 0.0, 1e6, "s");
    if (f["phase"].present()) {
      if (!w.formation.enabled) f["phase"].fail("a failure at a formation phase needs a formation");
      if (f["time"].present()) f["phase"].fail("give either time or phase, not both");
      s.phase_rad = f["phase"].number(0.0, -M_PI, M_PI, "rad");
    }
    w.failures.push_back(s);
    w.failure_time_where.push_back(f["time"].node().IsDefined() ? f["time"].where() : "");
  }

  const Field inject = root["inject"];
  inject.expect_sequence();
  for (size_t i = 0; i < inject.size(); ++i) {
    const Field f = inject.at(i);
    if (!f.present() || !f.node().IsMap()) f.fail("expected a mapping {vehicle, time, into}");
    f.only_keys({"vehicle", "time", "into"});
    InjectSpec s;
    const std::string vname = f["vehicle"].string("0");
    s.vehicle = -1;
    for (size_t k = 0; k < w.vehicles.size(); ++k)
      if (w.vehicles[k].name == vname || std::to_string(k) == vname) s.vehicle = static_cast<int>(k);
    if (s.vehicle < 0)
      f["vehicle"].fail("no vehicle '" + vname + "' (give an index 0.." + std::to_string(w.vehicles.size() - 1) +
                        " or a name)");
    s.time_s = f["time"].number(0.0, 0.0, 1e6, "s");
    s.into = f["into"].string("force");
    if (s.into != "force" && s.into != "controller")
      f["into"].fail("unknown target '" + s.into + "' (known: force, controller)");
    if (s.into == "controller" && w.vehicles[s.vehicle].controller.type == "hover_pd")
      f["into"].fail("vehicle '" + w.vehicles[s.vehicle].name + "' flies hover_pd, which has no adaptive law");
    w.inject.push_back(s);
  }

  const Field pw = root["propwash"];
  pw.only_keys({"enabled", "spreading_rate", "cutoff_widths", "disk_samples"});
  w.propwash.enabled = pw["enabled"].boolean(w.formation.enabled);
  w.propwash.spreading_rate = pw["spreading_rate"].positive(w.propwash.spreading_rate, "");
  w.propwash.cutoff_widths = pw["cutoff_widths"].positive(w.propwash.cutoff_widths, "");
  w.propwash.disk_samples = static_cast<int>(pw["disk_samples"].integer(w.propwash.disk_samples, 1, 64));
  const Field col = root["collisions"];
  col.only_keys({"dynamics"});
  w.collisions.dynamics = col["dynamics"].boolean(w.collisions.dynamics);

  const Field out = root["outputs"];
  out.only_keys({"timeseries", "summary"});
  w.outputs.timeseries = out["timeseries"].boolean(true);
  w.outputs.summary = out["summary"].boolean(true);
  return w;
}

std::string Stem(const std::string& path) {
  std::string s = path.substr(path.find_last_of('/') + 1);
  const size_t dot = s.rfind('.');
  return dot == std::string::npos ? s : s.substr(0, dot);
}

}  // namespace

std::string ContentHash(const std::string& text) {
  uint64_t h = 1469598103934665603ULL;  // FNV-1a, 64 bits
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

namespace {

// Error messages are one line of reasonable length whatever the input:
// control characters quoted, a long scalar cut short.
std::string OneLine(const std::string& msg) {
  std::string out;
  for (unsigned char c : msg) {
    if (c == '\n') out += "\\n";
    else if (c == '\r') out += "\\r";
    else if (c < 0x20 || c == 0x7f) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02x", c);
      out += hex;
    } else {
      out += static_cast<char>(c);
    }
  }
  constexpr size_t kMax = 400;
  if (out.size() > kMax) out = out.substr(0, kMax) + "...";
  return out;
}

WorldSpec ParseScenarioText(const std::string& text, const std::string& source,
                            const std::vector<std::string>& overrides);

}  // namespace

WorldSpec ParseScenario(const std::string& text, const std::string& source, const std::vector<std::string>& overrides) {
  try {
    return ParseScenarioText(text, source, overrides);
  } catch (const ScenarioError& e) {
    throw ScenarioError(OneLine(e.what()));
  }
}

namespace {

WorldSpec ParseScenarioText(const std::string& text, const std::string& source,
                            const std::vector<std::string>& overrides) {
  Source src{source, {}};
  // An override with a control character (a NUL cuts a message short) is
  // refused before it is read (found by the fuzzer).
  for (const std::string& kv : overrides)
    for (unsigned char c : kv)
      if (c < 0x20 || c == 0x7f) throw ScenarioError("--set " + Clip(OneLine(kv)) + ": error: control character in the override");
  auto at = [&](int line, int col) { return source + ":" + std::to_string(line + 1) + ":" + std::to_string(col + 1); };
  // YAML is text: a control character other than tab, newline or carriage
  // return (a NUL, say) means a binary file, not a typo.
  {
    int line = 0, col = 0;
    for (unsigned char c : text) {
      if (c < 0x20 && c != '\t' && c != '\n' && c != '\r') {
        char hex[8];
        std::snprintf(hex, sizeof hex, "0x%02x", c);
        throw ScenarioError(at(line, col) + ": error: binary data (byte " + hex + "), not a YAML scenario");
      }
      if (c == '\n') {
        ++line;
        col = 0;
      } else {
        ++col;
      }
    }
  }
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::DeepRecursion& e) {
    throw ScenarioError(at(std::max(0, e.mark.line), std::max(0, e.mark.column)) +
                        ": error: invalid YAML: nested too deeply (" + std::to_string(e.depth()) + " levels)");
  } catch (const YAML::Exception& e) {
    throw ScenarioError(at(std::max(0, e.mark.line), std::max(0, e.mark.column)) + ": error: invalid YAML: " + e.msg);
  }
  if (root.IsNull() || !root.IsDefined()) root = YAML::Node(YAML::NodeType::Map);
  if (!root.IsMap()) {
    const YAML::Mark m = root.Mark();
    throw ScenarioError(at(std::max(0, m.line), std::max(0, m.column)) +
                        ": error: expected a mapping of scenario keys at the top level");
  }
  WorldSpec w;
  // Any yaml-cpp exception a check below did not foresee still names a place.
  try {
    for (const auto& kv : overrides) ApplyOverride(root, kv, src);
    w = Parse(Field(root, "", &src, root.Mark()));
  } catch (const YAML::Exception& e) {
    throw ScenarioError(at(std::max(0, e.mark.line), std::max(0, e.mark.column)) + ": error: " + e.msg);
  }
  w.source = source;
  w.text = text;
  w.content_hash = ContentHash(text);
  w.overrides = overrides;
  if (w.name.empty()) w.name = Stem(source);
  return w;
}

}  // namespace

WorldSpec LoadScenario(const std::string& path, const std::vector<std::string>& overrides) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw ScenarioError(path + ":1:1: error: is a folder, not a scenario file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioError(path + ":1:1: error: cannot open the scenario file");
  // Scenario files are a few kB: a huge file is the wrong file, and is
  // refused before it is read.
  const uintmax_t size = std::filesystem::file_size(path, ec);
  if (!ec && size > kMaxScenarioBytes)
    throw ScenarioError(path + ":1:1: error: the file is " + std::to_string(size) + " bytes; a scenario file is at most " +
                        std::to_string(kMaxScenarioBytes) + " bytes");
  std::stringstream ss;
  ss << in.rdbuf();
  if (ss.str().size() > kMaxScenarioBytes)  // a pipe or a device has no size to ask
    throw ScenarioError(path + ":1:1: error: more than " + std::to_string(kMaxScenarioBytes) +
                        " bytes; a scenario file is at most that");
  return ParseScenario(ss.str(), path, overrides);
}

}  // namespace raven::worlds
