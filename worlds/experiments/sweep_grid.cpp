// The sweep's grid: the command line's axis options, the definition and
// its JSON, the decoding of an index and the scenario of one point.
#include "worlds/experiments/sweep_grid.h"

#include <limits>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

#include "engine/random.h"
#include "worlds/experiments/internal/sweep_format.h"

namespace raven::worlds {
using internal::Fmt;
using internal::Trim;
namespace {

double ParseNumber(const std::string& text, const std::string& option) {
  const std::string t = Trim(text);
  char* end = nullptr;
  const double v = std::strtod(t.c_str(), &end);
  if (t.empty() || *end || !std::isfinite(v))
    throw std::invalid_argument(option + ": '" + text + "' is not a finite number");
  return v;
}

// Splits at commas outside brackets and quotes.
std::vector<std::string> SplitTopLevel(const std::string& s) {
  std::vector<std::string> out;
  std::string cur;
  int depth = 0;
  char quote = 0;
  for (char c : s) {
    if (quote) {
      if (c == quote) quote = 0;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '[' || c == '{') {
      ++depth;
    } else if (c == ']' || c == '}') {
      --depth;
    } else if (c == ',' && depth == 0) {
      out.push_back(cur);
      cur.clear();
      continue;
    }
    cur += c;
  }
  out.push_back(cur);
  return out;
}

// Entries of the scenario's own vehicles list (a formation may add more):
// the vehicles a combination sets the controller of. 0 for a scenario the
// parser rejects (PointSpec's own parse then reports why).
int ListedVehicles(const SweepDefinition& d) {
  try {
    return ParseScenario(d.world_text, d.world_path).listed_vehicles;
  } catch (const ScenarioError&) {
    return 0;
  }
}

}  // namespace

// ---------------------------------------------------------------- parsing

std::vector<double> ParseThetaList(const std::string& text) {
  const std::string opt = "--theta-fail";
  std::vector<double> v;
  if (text.find(':') != std::string::npos) {
    std::vector<std::string> parts;
    std::stringstream ss(text);
    for (std::string p; std::getline(ss, p, ':');) parts.push_back(p);
    if (parts.size() != 3)
      throw std::invalid_argument(opt + ": expected START:STOP:COUNT (e.g. -3.14159:3.14159:360), got '" + text + "'");
    const double a = ParseNumber(parts[0], opt), b = ParseNumber(parts[1], opt);
    const double n = ParseNumber(parts[2], opt);
    if (n < 1 || n != std::floor(n) || n > 1e6)
      throw std::invalid_argument(opt + ": COUNT must be a whole number in 1..1000000, got '" + parts[2] + "'");
    if (!(b > a)) throw std::invalid_argument(opt + ": STOP must be greater than START in '" + text + "'");
    // COUNT points over [START, STOP): a full circle has no repeated end.
    for (int k = 0; k < static_cast<int>(n); ++k) v.push_back(a + (b - a) * k / n);
  } else {
    for (const std::string& p : SplitTopLevel(text)) v.push_back(ParseNumber(p, opt));
  }
  for (double x : v)
    if (x < -M_PI - 1e-12 || x > M_PI + 1e-12)
      throw std::invalid_argument(opt + ": " + Fmt(x, "%g") + " rad is outside [-pi, pi]");
  for (double& x : v) x = std::clamp(x, -M_PI, M_PI);
  return v;
}

std::vector<double> ParseSeverityList(const std::string& text) {
  std::vector<double> v;
  for (const std::string& p : SplitTopLevel(text)) {
    const double s = ParseNumber(p, "--loss");
    if (!(s >= 0.0 && s <= 1.0))
      throw std::invalid_argument("--loss: " + Trim(p) +
                                  " is not a loss fraction in [0, 1] (0.75 is a 75% loss, leaving lambda = 0.25; "
                                  "1 is the rotor's complete loss)");
    v.push_back(s);
  }
  return v;
}

std::vector<SweepCombo> ParseCombos(const std::string& text, const std::vector<std::string>& user) {
  static const std::vector<std::string> laws = {"baseline", "mrac", "cmrac", "apc", "bgf", "capc", "tdr", "ftc"};
  std::vector<SweepCombo> out;
  const std::string t = Trim(text);
  const std::vector<std::string> items =
      t == "all" ? std::vector<std::string>{"bi-bo", "bi-ao", "ai-bo", "ai-ao"} : SplitTopLevel(t);
  for (const std::string& raw : items) {
    const std::string item = Trim(raw);
    const size_t dash = item.rfind('-');
    if (dash == std::string::npos)
      throw std::invalid_argument("--combos: '" + item + "' is not INNER-OUTER (e.g. bi-bo, ai-ao, cmrac-ao)");
    SweepCombo c;
    c.label = item;
    const std::string in = item.substr(0, dash), outer = item.substr(dash + 1);
    if (std::find(user.begin(), user.end(), in) != user.end()) {
      c.inner = in;
      c.user = true;
    } else if (in == "bi")
      c.inner = "baseline";
    else if (in == "ai")
      c.inner = "mrac";
    else if (std::find(laws.begin(), laws.end(), in) != laws.end())
      c.inner = in;
    else
      throw std::invalid_argument("--combos: unknown inner loop '" + in + "' in '" + item +
                                  "' (bi, ai = mrac, or baseline, mrac, cmrac, apc, bgf, capc, tdr, ftc; a controller "
                                  "of yours flies in a sweep from Python: raven.sweep(..., inner=...))");
    if (outer == "bo")
      c.adaptive_outer = false;
    else if (outer == "ao")
      c.adaptive_outer = true;
    else
      throw std::invalid_argument("--combos: unknown outer loop '" + outer + "' in '" + item + "' (bo or ao)");
    for (const auto& o : out)
      if (o.label == c.label) throw std::invalid_argument("--combos: '" + item + "' is listed twice");
    out.push_back(c);
  }
  return out;
}

SweepAxis ParseSetAxis(const std::string& text) {
  const size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0)
    throw std::invalid_argument("--set: expected key=v1,v2,... (e.g. --set delay=0,0.02,0.04), got '" + text + "'");
  SweepAxis a;
  a.key = Trim(text.substr(0, eq));
  for (const std::string& v : SplitTopLevel(text.substr(eq + 1))) {
    if (Trim(v).empty()) throw std::invalid_argument("--set " + a.key + ": an empty value in '" + text + "'");
    a.values.push_back(Trim(v));
  }
  return a;
}

// ---------------------------------------------------------------- definition

long long SweepDefinition::size() const {
  long long n = std::max<size_t>(1, theta_rad.size());
  n *= std::max<size_t>(1, severity.size());
  n *= std::max<size_t>(1, combos.size());
  // Saturating: a grid past any sweep's size reads as the largest number,
  // which StartOnRank0 refuses (kMaxSweepMissions) instead of overflowing.
  for (const auto& a : sets)
    n = a.values.empty() || n <= std::numeric_limits<long long>::max() / static_cast<long long>(a.values.size())
            ? n * static_cast<long long>(a.values.size())
            : std::numeric_limits<long long>::max();
  const long long k = std::max(1, seeds);
  return n <= std::numeric_limits<long long>::max() / k ? n * k : std::numeric_limits<long long>::max();
}

std::string SweepDefinition::world_hash() const { return ContentHash(world_text); }

nlohmann::json SweepDefinition::to_json() const {
  nlohmann::json j;
  j["world_path"] = world_path;
  j["world_hash"] = world_hash();
  j["world_text"] = world_text;
  j["theta_fail_rad"] = theta_rad;
  j["severity"] = severity;
  j["combos"] = nlohmann::json::array();
  for (const auto& c : combos) j["combos"].push_back(c.label);
  std::vector<std::string> user;
  for (const auto& c : combos)
    if (c.user && std::find(user.begin(), user.end(), c.inner) == user.end()) user.push_back(c.inner);
  if (!user.empty()) j["user_controllers"] = user;
  j["sets"] = nlohmann::json::array();
  for (const auto& a : sets) j["sets"].push_back({{"key", a.key}, {"values", a.values}});
  j["seeds"] = seeds;
  j["seed"] = seed;
  j["after_failure_s"] = after_failure_s;
  j["missions"] = size();
  return j;
}

SweepDefinition SweepDefinition::FromJson(const nlohmann::json& j) {
  try {
    SweepDefinition d;
    d.world_path = j.at("world_path").get<std::string>();
    d.world_text = j.at("world_text").get<std::string>();
    d.theta_rad = j.at("theta_fail_rad").get<std::vector<double>>();
    d.severity = j.at("severity").get<std::vector<double>>();
    std::string combos;
    for (const auto& c : j.at("combos")) combos += (combos.empty() ? "" : ",") + c.get<std::string>();
    std::vector<std::string> user;
    if (j.contains("user_controllers")) user = j.at("user_controllers").get<std::vector<std::string>>();
    if (!combos.empty()) d.combos = ParseCombos(combos, user);
    for (const auto& a : j.at("sets"))
      d.sets.push_back({a.at("key").get<std::string>(), a.at("values").get<std::vector<std::string>>()});
    d.seeds = j.at("seeds").get<int>();
    d.seed = j.at("seed").get<uint64_t>();
    d.after_failure_s = j.at("after_failure_s").get<double>();
    if (d.world_hash() != j.at("world_hash").get<std::string>())
      throw std::runtime_error("the scenario text does not match its recorded hash");
    return d;
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(std::string("not a sweep definition: ") + e.what());
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(std::string("not a sweep definition: ") + e.what());
  }
}

SweepPoint DecodePoint(const SweepDefinition& d, long long index) {
  if (index < 0 || index >= d.size())
    throw std::out_of_range("grid index " + std::to_string(index) + " is outside 0.." + std::to_string(d.size() - 1));
  SweepPoint p;
  p.index = index;
  long long r = index;
  auto take = [&r](size_t n) {
    const int k = static_cast<int>(r % static_cast<long long>(n));
    r /= static_cast<long long>(n);
    return k;
  };
  if (!d.theta_rad.empty()) p.theta = take(d.theta_rad.size());
  if (!d.severity.empty()) p.severity = take(d.severity.size());
  if (!d.combos.empty()) p.combo = take(d.combos.size());
  for (const auto& a : d.sets) p.sets.push_back(take(a.values.size()));
  p.seed_rep = take(std::max(1, d.seeds));
  // Every coordinate but the combination (common random numbers across loops).
  uint64_t h = engine::Mix64(d.seed);
  auto mix = [&h](long long c, uint64_t salt) { h = engine::Mix64(h ^ (static_cast<uint64_t>(c + 1) * salt)); };
  mix(p.theta, 0x9e3779b97f4a7c15ULL);
  mix(p.severity, 0xc2b2ae3d27d4eb4fULL);
  for (int s : p.sets) mix(s, 0x165667b19e3779f9ULL);
  mix(p.seed_rep, 0x27d4eb2f165667c5ULL);
  p.mission_seed = h >> 1;  // stays a non-negative long long on the command line
  return p;
}

WorldSpec PointSpec(const SweepDefinition& d, const SweepPoint& p) {
  std::vector<std::string> sets;
  for (size_t a = 0; a < d.sets.size(); ++a) sets.push_back(d.sets[a].key + "=" + d.sets[a].values[p.sets[a]]);
  if (p.theta >= 0) sets.push_back("failures.0.phase=" + Fmt(d.theta_rad[p.theta], "%.17g"));
  if (p.severity >= 0) sets.push_back("failures.0.lambda=" + Fmt(1.0 - d.severity[p.severity], "%.17g"));
  if (p.combo >= 0) {
    const SweepCombo& c = d.combos[p.combo];
    const int listed = ListedVehicles(d);
    // A controller of the user's flies vehicles compiled with the baseline
    // (AttachControllers), as compare's do.
    const std::string type = c.user ? "baseline" : c.inner;
    for (int i = 0; i < listed; ++i) sets.push_back("vehicles." + std::to_string(i) + ".controller.type=" + type);
    sets.push_back(std::string("formation.adaptive=") + (c.adaptive_outer ? "true" : "false"));
  }
  WorldSpec spec = ParseScenario(d.world_text, d.world_path, sets);
  spec.seed = p.mission_seed;
  spec.outputs.timeseries = false;
  spec.outputs.summary = false;
  return spec;
}

// ---------------------------------------------------------------- description

std::string ScenarioLossText(const SweepDefinition& d) {
  try {
    const WorldSpec base = ParseScenario(d.world_text, d.world_path);
    return base.failures.empty() ? "" : Fmt(1.0 - base.failures[0].lambda, "%.17g");
  } catch (const ScenarioError&) {
    return "";
  }
}

std::string DescribeGrid(const SweepDefinition& d) {
  WorldSpec base;
  bool parsed = true;
  try {
    base = ParseScenario(d.world_text, d.world_path);
  } catch (const ScenarioError&) {
    parsed = false;  // the checks before flying report why
  }
  const vehicles::FailureSpec* first = parsed && !base.failures.empty() ? &base.failures[0] : nullptr;
  auto join = [](const std::vector<std::string>& v, const char* sep) {
    std::string s;
    for (const auto& x : v) s += (s.empty() ? "" : sep) + x;
    return s;
  };
  std::vector<std::string> axes;
  if (!d.theta_rad.empty()) {
    const auto [lo, hi] = std::minmax_element(d.theta_rad.begin(), d.theta_rad.end());
    axes.push_back("theta_fail " + std::to_string(d.theta_rad.size()) + " value" +
                   (d.theta_rad.size() > 1 ? "s in [" + Fmt(*lo, "%.6g") + ", " + Fmt(*hi, "%.6g") + "] rad"
                                           : " " + Fmt(*lo, "%.6g") + " rad"));
  } else {
    std::string own = "the scenario's own failure";
    if (first && !std::isnan(first->phase_rad))
      own += " phase, " + Fmt(first->phase_rad, "%.6g") + " rad";
    else if (first)
      own += " time, " + Fmt(first->time_s, "%.6g") + " s";
    else if (parsed)
      own = "no failure in the scenario";
    axes.push_back("theta_fail: " + own + " (no --theta-fail; figs. 6-5/6-6 use -3.14159:3.14159:360)");
  }
  std::vector<std::string> v;
  for (double x : d.severity) v.push_back(Fmt(x, "%.6g"));
  axes.push_back(!d.severity.empty() ? "loss " + join(v, ", ")
                 : first             ? "loss: the scenario's, " + Fmt(1.0 - first->lambda, "%.6g") + " (lambda " +
                               Fmt(first->lambda, "%.6g") + " left)"
                         : "loss: the scenario's");
  v.clear();
  for (const auto& c : d.combos) v.push_back(c.label);
  axes.push_back(!d.combos.empty() ? "loops " + join(v, ", ") : "loops: the scenario's own");
  for (const auto& a : d.sets) axes.push_back(a.key + " " + join(a.values, ", "));
  axes.push_back(std::to_string(d.seeds) + (d.seeds == 1 ? " seed" : " seeds"));
  const long long n = d.size();
  return "grid: " + join(axes, " x ") + " = " + std::to_string(n) + (n == 1 ? " mission" : " missions");
}

}  // namespace raven::worlds
