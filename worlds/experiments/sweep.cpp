#include "worlds/experiments/sweep.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <yaml-cpp/yaml.h>

#include "engine/log.h"
#include "engine/random.h"
#ifdef RAVEN_HAVE_MPI
#include <mpi.h>
#endif
#include "render/plot_sweep.h"

namespace raven::worlds {
namespace fs = std::filesystem;
namespace {

constexpr const char* kJournalHeader = "# raven sweep journal v1";

std::string Fmt(double x, const char* f = "%.10g") {
  if (!std::isfinite(x)) return "";
  char b[48];
  std::snprintf(b, sizeof b, f, x);
  return b;
}

std::string Trim(std::string s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
  size_t i = 0;
  while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
  return s.substr(i);
}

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

std::string FormatDuration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  const long long t = std::llround(s);
  char b[32];
  if (t >= 3600) std::snprintf(b, sizeof b, "%lldh%02lldm", t / 3600, (t / 60) % 60);
  else if (t >= 60) std::snprintf(b, sizeof b, "%lldm%02llds", t / 60, t % 60);
  else std::snprintf(b, sizeof b, "%llds", t);
  return b;
}

using engine::WriteTextAtomic;

// Column positions used by the regions table.
struct Cols {
  int theta, severity, combo, seed_rep, status, down, collisions, pillar, trailing, leading, opposite, other, wall,
      d_min, tracking, formation;
  std::vector<int> sets;
};

Cols FindCols(const std::vector<std::string>& names) {
  auto at = [&](const std::string& n) {
    const auto it = std::find(names.begin(), names.end(), n);
    return it == names.end() ? -1 : static_cast<int>(it - names.begin());
  };
  Cols c{at("theta_fail_rad"), at("severity"), at("combo"), at("seed_rep"), at("status"), at("failed_vehicle_down"),
         at("collisions"), at("c_pillar"), at("c_trailing"), at("c_leading"), at("c_opposite"), at("c_other"),
         at("c_wall"), at("d_min_m"), at("tracking_error"), at("formation_error"), {}};
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i].rfind("set:", 0) == 0) c.sets.push_back(static_cast<int>(i));
  return c;
}

double NumOr(const std::string& s, double dflt) {
  if (s.empty()) return dflt;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  return *end ? dflt : v;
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
    const double s = ParseNumber(p, "--severity");
    if (!(s >= 0.0 && s < 1.0))
      throw std::invalid_argument("--severity: " + Trim(p) +
                                  " is not a loss fraction in [0, 1) (0.75 is a 75% loss; 1 would leave no rotor)");
    v.push_back(s);
  }
  return v;
}

std::vector<SweepCombo> ParseCombos(const std::string& text) {
  static const std::vector<std::string> laws = {"baseline", "mrac", "cmrac", "apc", "bgf", "capc", "tdr"};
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
    if (in == "bi") c.inner = "baseline";
    else if (in == "ai") c.inner = "mrac";
    else if (std::find(laws.begin(), laws.end(), in) != laws.end()) c.inner = in;
    else
      throw std::invalid_argument("--combos: unknown inner loop '" + in + "' in '" + item +
                                  "' (bi, ai = mrac, or baseline, mrac, cmrac, apc, bgf, capc, tdr)");
    if (outer == "bo") c.adaptive_outer = false;
    else if (outer == "ao") c.adaptive_outer = true;
    else throw std::invalid_argument("--combos: unknown outer loop '" + outer + "' in '" + item + "' (bo or ao)");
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
  for (const auto& a : sets) n *= static_cast<long long>(a.values.size());
  return n * std::max(1, seeds);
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
    if (!combos.empty()) d.combos = ParseCombos(combos);
    for (const auto& a : j.at("sets")) d.sets.push_back({a.at("key").get<std::string>(), a.at("values").get<std::vector<std::string>>()});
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
    int listed = 0;
    try {
      const YAML::Node root = YAML::Load(d.world_text);
      if (root.IsMap() && root["vehicles"] && root["vehicles"].IsSequence())
        listed = static_cast<int>(root["vehicles"].size());
    } catch (const YAML::Exception&) {
      // ParseScenario below reports the syntax error with its position.
    }
    for (int i = 0; i < listed; ++i) sets.push_back("vehicles." + std::to_string(i) + ".controller.type=" + c.inner);
    sets.push_back(std::string("formation.adaptive=") + (c.adaptive_outer ? "true" : "false"));
  }
  WorldSpec spec = ParseScenario(d.world_text, d.world_path, sets);
  spec.seed = p.mission_seed;
  spec.outputs.timeseries = false;
  spec.outputs.summary = false;
  return spec;
}

// ---------------------------------------------------------------- one mission

std::vector<std::string> RunColumns(const SweepDefinition& d) {
  std::vector<std::string> c{"index", "theta_fail_rad", "severity", "combo"};
  for (const auto& a : d.sets) c.push_back("set:" + a.key);
  for (const char* n : {"seed_rep", "seed", "status", "reason", "failure_time_s", "failed_vehicle_down", "collisions",
                        "vehicle_collisions", "obstacle_collisions", "c_pillar", "c_trailing", "c_leading",
                        "c_opposite", "c_other", "c_wall", "first_collision_s", "d_min_m", "d_min_time_s",
                        "tracking_error", "formation_error", "departure_radius_m", "simulated_s", "state_hash"})
    c.push_back(n);
  return c;
}

SweepRow RunPoint(const SweepDefinition& d, long long index, const RunOptions& extra) {
  const auto t0 = std::chrono::steady_clock::now();
  const SweepPoint p = DecodePoint(d, index);
  SweepRow row;
  row.index = index;
  std::vector<std::string>& f = row.fields;
  f.push_back(std::to_string(index));
  f.push_back(p.theta >= 0 ? Fmt(d.theta_rad[p.theta]) : "");
  f.push_back(p.severity >= 0 ? Fmt(d.severity[p.severity]) : "");
  f.push_back(p.combo >= 0 ? d.combos[p.combo].label : "");
  for (size_t a = 0; a < d.sets.size(); ++a) f.push_back(d.sets[a].values[p.sets[a]]);
  f.push_back(std::to_string(p.seed_rep));
  f.push_back(std::to_string(p.mission_seed));
  const size_t n_fixed = RunColumns(d).size();
  try {
    WorldSpec spec = PointSpec(d, p);
    if (!extra.out_dir.empty()) spec.outputs.timeseries = spec.outputs.summary = true;
    Simulation sim(spec);
    RunOptions ro = extra;
    ro.stop_after_failure_s = d.after_failure_s;
    ro.progress = false;
    ro.scenario_path = d.world_path;
    const RunSummary s = sim.run(ro);
    const SwarmMetrics& w = s.swarm;
    auto cls = [&w](std::initializer_list<const char*> names) {
      int n = 0;
      for (const char* k : names) {
        const auto it = w.collisions.find(k);
        if (it != w.collisions.end()) n += it->second;
      }
      return n;
    };
    double first_collision = NAN;
    for (const auto& e : s.events)
      if (e.kind == "collision") {
        first_collision = e.t_s;
        break;
      }
    int total = 0;
    for (const auto& kv : w.collisions) total += kv.second;
    // A state that left the finite numbers is a numerical failure, not a result.
    std::string bad;
    if (s.fault) bad = s.fault->describe() + " (seed " + std::to_string(spec.seed) + ")";
    for (const auto& v : s.vehicles)
      if (bad.empty() && !v.final_position_m.allFinite()) bad = "vehicle " + v.name + " position is not finite at the end";
    if (bad.empty() && (!std::isfinite(w.tracking_error) || !std::isfinite(w.formation_error)))
      bad = "tracking or formation error is not finite";
    const bool down = w.failed_vehicle >= 0 && s.vehicles[w.failed_vehicle].crashed;
    f.push_back(bad.empty() ? "ok" : "numerical");
    f.push_back(bad);
    f.push_back(Fmt(w.failure_time_s));
    f.push_back(down ? "1" : "0");
    f.push_back(std::to_string(total));
    f.push_back(std::to_string(w.vehicle_collisions));
    f.push_back(std::to_string(w.obstacle_collisions));
    f.push_back(std::to_string(cls({"pillar"})));
    f.push_back(std::to_string(cls({"trailing"})));
    f.push_back(std::to_string(cls({"leading"})));
    f.push_back(std::to_string(cls({"opposite"})));
    f.push_back(std::to_string(cls({"other", "other-pillar", "other-wall", "other-floor"})));
    f.push_back(std::to_string(cls({"wall"})));
    f.push_back(Fmt(first_collision));
    f.push_back(Fmt(w.d_min_m));
    f.push_back(Fmt(w.d_min_time_s));
    f.push_back(Fmt(w.tracking_error));
    f.push_back(Fmt(w.formation_error));
    f.push_back(Fmt(w.departure_radius_m));
    f.push_back(Fmt(s.simulated_s));
    f.push_back(s.state_hash);
  } catch (const std::exception& e) {
    f.push_back("error");
    std::string why = e.what();
    std::replace(why.begin(), why.end(), '\n', ' ');
    f.push_back(why);
  }
  f.resize(n_fixed);
  row.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return row;
}

// ---------------------------------------------------------------- CSV

std::string CsvLine(const std::vector<std::string>& fields) {
  std::string out;
  for (size_t i = 0; i < fields.size(); ++i) {
    if (i) out += ',';
    const std::string& s = fields[i];
    if (s.find_first_of(",\"\n\r") == std::string::npos) {
      out += s;
    } else {
      out += '"';
      for (char c : s) {
        if (c == '"') out += '"';
        out += (c == '\n' || c == '\r') ? ' ' : c;
      }
      out += '"';
    }
  }
  return out;
}

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool q = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (q) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cur += '"';
        ++i;
      } else if (c == '"') {
        q = false;
      } else {
        cur += c;
      }
    } else if (c == '"') {
      q = true;
    } else if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

// ---------------------------------------------------------------- regions

RegionTable ComputeRegions(const SweepDefinition& d, const std::vector<SweepRow>& rows) {
  const std::vector<std::string> names = RunColumns(d);
  const Cols c = FindCols(names);
  struct Class {
    const char* name;
    int col;  // -1: any collision
  };
  const std::vector<Class> classes = {{"any", c.collisions}, {"pillar", c.pillar},     {"trailing", c.trailing},
                                      {"leading", c.leading}, {"opposite", c.opposite}, {"other", c.other},
                                      {"wall", c.wall},       {"failed_down", c.down}};
  // Groups: severity, combination, --set values (theta and seeds inside).
  struct Group {
    std::vector<std::string> key;
    long long missions = 0, failed = 0;
    std::vector<long long> hits;
    std::map<int, std::vector<bool>> theta_hit;  // theta index -> per class: any seed hit
    double d_min = INFINITY, tracking = 0, formation = 0;
    long long n_ok = 0;
  };
  std::map<std::vector<std::string>, Group> groups;
  std::vector<std::vector<std::string>> order;
  std::map<std::string, int> theta_index;
  for (size_t k = 0; k < d.theta_rad.size(); ++k) theta_index[Fmt(d.theta_rad[k])] = static_cast<int>(k);
  for (const SweepRow& r : rows) {
    const auto& f = r.fields;
    std::vector<std::string> key{f[c.severity], f[c.combo]};
    for (int s : c.sets) key.push_back(f[s]);
    auto it = groups.find(key);
    if (it == groups.end()) {
      it = groups.emplace(key, Group{}).first;
      it->second.key = key;
      it->second.hits.assign(classes.size(), 0);
      order.push_back(key);
    }
    Group& g = it->second;
    ++g.missions;
    if (f[c.status] != "ok") {
      ++g.failed;
      continue;
    }
    ++g.n_ok;
    const int ti = theta_index.count(f[c.theta]) ? theta_index[f[c.theta]] : -1;
    std::vector<bool>& th = g.theta_hit[ti];
    th.resize(classes.size(), false);
    for (size_t k = 0; k < classes.size(); ++k) {
      const bool hit = NumOr(f[classes[k].col], 0) > 0;
      if (hit) {
        ++g.hits[k];
        th[k] = true;
      }
    }
    g.d_min = std::min(g.d_min, NumOr(f[c.d_min], INFINITY));
    g.tracking += NumOr(f[c.tracking], 0);
    g.formation += NumOr(f[c.formation], 0);
  }
  // Groups in grid order (severity, then combination, then sets), not text order.
  std::sort(order.begin(), order.end(), [&](const auto& a, const auto& b) {
    auto rank = [&](const std::vector<std::string>& k) {
      std::vector<double> r;
      r.push_back(k[0].empty() ? 0 : NumOr(k[0], 0));
      int ci = 0;
      for (size_t i = 0; i < d.combos.size(); ++i)
        if (d.combos[i].label == k[1]) ci = static_cast<int>(i);
      r.push_back(ci);
      for (size_t s = 0; s < d.sets.size(); ++s) {
        const auto& vals = d.sets[s].values;
        r.push_back(static_cast<double>(std::find(vals.begin(), vals.end(), k[2 + s]) - vals.begin()));
      }
      return r;
    };
    return rank(a) < rank(b);
  });
  // Arcs: maximal runs of consecutive theta samples (in angle order) where
  // any seed saw the class; a run through the end of a full circle joins the
  // run at its start.
  std::vector<int> by_angle(d.theta_rad.size());
  for (size_t k = 0; k < by_angle.size(); ++k) by_angle[k] = static_cast<int>(k);
  std::sort(by_angle.begin(), by_angle.end(), [&](int a, int b) { return d.theta_rad[a] < d.theta_rad[b]; });
  bool full_circle = false;
  if (by_angle.size() >= 2) {
    const double step = d.theta_rad[by_angle[1]] - d.theta_rad[by_angle[0]];
    const double gap = d.theta_rad[by_angle.front()] + 2 * M_PI - d.theta_rad[by_angle.back()];
    full_circle = std::abs(gap - step) < 1e-6 * std::max(1.0, step) + 1e-9;
  }
  auto arcs = [&](const Group& g, size_t cls) {
    std::vector<std::pair<double, double>> out;
    const size_t n = by_angle.size();
    auto hit = [&](size_t k) {
      const auto it = g.theta_hit.find(by_angle[k]);
      return it != g.theta_hit.end() && it->second.size() > cls && it->second[cls];
    };
    for (size_t k = 0; k < n;) {
      if (!hit(k)) {
        ++k;
        continue;
      }
      size_t e = k;
      while (e + 1 < n && hit(e + 1)) ++e;
      out.push_back({d.theta_rad[by_angle[k]], d.theta_rad[by_angle[e]]});
      k = e + 1;
    }
    if (full_circle && out.size() >= 2 && hit(0) && hit(n - 1)) {
      out.front().first = out.back().first;  // the arc wraps through +-pi
      out.pop_back();
    }
    return out;
  };
  RegionTable t;
  // CSV: one row per group and class.
  std::vector<std::string> head{"severity", "combo"};
  for (const auto& a : d.sets) head.push_back("set:" + a.key);
  for (const char* h : {"class", "missions", "failed", "hits", "share", "arcs_rad"}) head.push_back(h);
  t.csv = CsvLine(head) + "\n";
  // Markdown.
  std::ostringstream md;
  md << "| severity | combo |";
  for (const auto& a : d.sets) md << " " << a.key << " |";
  md << " missions | any collision | pillar | trailing | leading | opposite | other | wall | failed vehicle down "
        "| min d_min m | mean tracking err | mean formation err |\n|---|---|";
  for (size_t s = 0; s < d.sets.size(); ++s) md << "---|";
  md << "---|---|---|---|---|---|---|---|---|---|---|---|\n";
  std::ostringstream arcs_md;
  t.json = nlohmann::json::array();
  for (const auto& key : order) {
    const Group& g = groups.at(key);
    nlohmann::json gj;
    gj["severity"] = key[0];
    gj["combo"] = key[1];
    for (size_t s = 0; s < d.sets.size(); ++s) gj["set:" + d.sets[s].key] = key[2 + s];
    gj["missions"] = g.missions;
    gj["failed"] = g.failed;
    std::string label = (key[0].empty() ? std::string() : Fmt(100 * NumOr(key[0], 0), "%.0f") + "% loss, ") + key[1];
    for (size_t s = 0; s < d.sets.size(); ++s) label += ", " + d.sets[s].key + "=" + key[2 + s];
    md << "| " << (key[0].empty() ? "-" : Fmt(100 * NumOr(key[0], 0), "%.0f") + "%") << " | "
       << (key[1].empty() ? "-" : key[1]) << " |";
    for (size_t s = 0; s < d.sets.size(); ++s) md << " " << key[2 + s] << " |";
    md << " " << g.missions << (g.failed ? " (" + std::to_string(g.failed) + " failed)" : "") << " |";
    arcs_md << "- " << label << ":";
    for (size_t k = 0; k < classes.size(); ++k) {
      const double share = g.n_ok ? static_cast<double>(g.hits[k]) / g.n_ok : NAN;
      const auto a = arcs(g, k);
      std::string arcs_txt;
      nlohmann::json aj = nlohmann::json::array();
      for (const auto& [lo, hi] : a) {
        arcs_txt += (arcs_txt.empty() ? "" : ";") + Fmt(lo, "%.4f") + ":" + Fmt(hi, "%.4f");
        aj.push_back({lo, hi});
      }
      std::vector<std::string> line{key[0], key[1]};
      for (size_t s = 0; s < d.sets.size(); ++s) line.push_back(key[2 + s]);
      for (const std::string& x : {std::string(classes[k].name), std::to_string(g.missions),
                                   std::to_string(g.failed), std::to_string(g.hits[k]), Fmt(share, "%.6f"), arcs_txt})
        line.push_back(x);
      t.csv += CsvLine(line) + "\n";
      gj["classes"][classes[k].name] = {{"hits", g.hits[k]}, {"share", std::isfinite(share) ? nlohmann::json(share) : nlohmann::json()}, {"arcs_rad", aj}};
      md << " " << (std::isfinite(share) ? Fmt(100 * share, "%.1f") + "%" : "-") << " |";
      if (k == 0) {
        if (a.empty()) arcs_md << " none";
        for (size_t i = 0; i < a.size(); ++i)
          arcs_md << (i ? "," : "") << " [" << Fmt(a[i].first * 180 / M_PI, "%.0f") << ", "
                  << Fmt(a[i].second * 180 / M_PI, "%.0f") << "] deg";
        arcs_md << "\n";
      }
    }
    md << " " << (std::isfinite(g.d_min) ? Fmt(g.d_min, "%.3f") : "-") << " | "
       << (g.n_ok ? Fmt(g.tracking / g.n_ok, "%.3f") : "-") << " | " << (g.n_ok ? Fmt(g.formation / g.n_ok, "%.3f") : "-")
       << " |\n";
    t.json.push_back(gj);
  }
  t.markdown = md.str();
  if (!d.theta_rad.empty()) t.markdown += "\nCollision arcs of theta_fail (any class; samples where any seed collided):\n" + arcs_md.str();
  return t;
}

// ---------------------------------------------------------------- the sweep

namespace {

struct Journal {
  std::vector<SweepRow> rows;  // complete lines, first occurrence of each index
  std::string text;            // the complete lines as read (for rewriting)
};

SweepRow ParseJournalLine(const std::string& line, size_t ncols, long long size, const std::string& where) {
  std::vector<std::string> f = SplitCsvLine(line);
  if (f.size() != ncols + 1) throw std::runtime_error(where + ": a journal line has " + std::to_string(f.size()) +
                                                      " fields, expected " + std::to_string(ncols + 1));
  SweepRow r;
  char* end = nullptr;
  r.index = std::strtoll(f[0].c_str(), &end, 10);
  if (f[0].empty() || *end || r.index < 0 || r.index >= size)
    throw std::runtime_error(where + ": a journal line has index '" + f[0] + "' outside the grid");
  r.wall_s = NumOr(f.back(), 0.0);
  f.pop_back();
  r.fields = std::move(f);
  return r;
}

Journal ReadJournal(const std::string& path, const SweepDefinition& d) {
  Journal j;
  std::ifstream in(path, std::ios::binary);
  if (!in) return j;
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string all = ss.str();
  const size_t ncols = RunColumns(d).size();
  std::set<long long> seen;
  size_t pos = 0, lineno = 0;
  while (pos < all.size()) {
    const size_t nl = all.find('\n', pos);
    if (nl == std::string::npos) break;  // a torn last line: the mission is re-run
    const std::string line = all.substr(pos, nl - pos);
    ++lineno;
    if (lineno == 1) {
      if (line.rfind(kJournalHeader, 0) != 0) throw std::runtime_error(path + ":1: not a raven sweep journal");
    } else if (!line.empty()) {
      SweepRow r = ParseJournalLine(line, ncols, d.size(), path + ":" + std::to_string(lineno));
      if (seen.insert(r.index).second) j.rows.push_back(std::move(r));
    }
    j.text += line + "\n";
    pos = nl + 1;
  }
  return j;
}

std::string JournalLine(const SweepRow& r) {
  std::vector<std::string> f = r.fields;
  f.push_back(Fmt(r.wall_s, "%.6f"));
  return CsvLine(f) + "\n";
}

int EnvInt(const char* name, int dflt) {
  const char* v = std::getenv(name);
  if (!v || !*v) return dflt;
  char* end = nullptr;
  const long x = std::strtol(v, &end, 10);
  return *end ? dflt : static_cast<int>(x);
}

class Progress {
 public:
  Progress(long long todo, bool on) : todo_(todo), on_(on), tty_(on && isatty(fileno(stderr))) {}
  void update(long long done, bool force = false) {
    if (!on_) return;
    const double t = Elapsed();
    if (!force && t - last_ < (tty_ ? 0.25 : 10.0)) return;
    last_ = t;
    last_done_ = done;
    const double rate = t > 0 ? done / t : 0;
    const double left = rate > 0 ? (todo_ - done) / rate : NAN;
    const double pct = todo_ ? 100.0 * done / todo_ : 100.0;
    if (tty_) {
      const int w = 28, fill = static_cast<int>(w * done / std::max(1LL, todo_));
      std::fprintf(stderr, "\r  sweep [%s%s] %lld/%lld %3.0f%%  %.1f missions/s  %s left   ",
                   std::string(fill, '#').c_str(), std::string(w - fill, '.').c_str(), done, todo_, pct, rate,
                   FormatDuration(left).c_str());
    } else {
      std::fprintf(stderr, "sweep: %lld/%lld missions (%.0f%%), %.1f missions/s, about %s left\n", done, todo_, pct, rate,
                   FormatDuration(left).c_str());
    }
    std::fflush(stderr);
  }
  void finish(long long done) {
    if (!on_) return;
    if (done != last_done_ || tty_) update(done, true);
    if (tty_) std::fprintf(stderr, "\n");
  }
  double Elapsed() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count(); }

 private:
  long long todo_;
  bool on_, tty_;
  double last_ = -1e9;
  long long last_done_ = -1;
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
};

#ifdef RAVEN_HAVE_MPI
constexpr int kTagRow = 11, kTagDone = 12;
#endif

}  // namespace

namespace {
// Fig. 6-5/6-6 style: one polar panel per severity (and --set value), one
// ring per combination, a mark at each theta_fail whose mission collided,
// coloured by class.
std::vector<std::string> PlotRegionsFigure(const SweepDefinition& d, const std::vector<SweepRow>& rows,
                                           const std::string& png) {
  const Cols c = FindCols(RunColumns(d));
  std::vector<render::RegionPanel> panels;
  std::map<std::vector<std::string>, size_t> panel_of;
  for (const SweepRow& r : rows) {
    const auto& f = r.fields;
    std::vector<std::string> key{f[c.severity]};
    for (int s : c.sets) key.push_back(f[s]);
    if (!panel_of.count(key)) {
      render::RegionPanel p;
      p.title = key[0].empty() ? std::string("scenario's failure") : Fmt(100 * NumOr(key[0], 0), "%.0f") + "% loss";
      for (size_t s = 0; s < d.sets.size(); ++s) p.title += ", " + d.sets[s].key + " = " + key[1 + s];
      for (const auto& cb : d.combos) p.rings.push_back(render::RegionRing{cb.label, {}});
      if (d.combos.empty()) p.rings.push_back(render::RegionRing{"scenario", {}});
      panel_of[key] = panels.size();
      panels.push_back(p);
    }
    render::RegionPanel& p = panels[panel_of[key]];
    size_t ring = 0;
    for (size_t k = 0; k < d.combos.size(); ++k)
      if (d.combos[k].label == f[c.combo]) ring = k;
    if (f[c.status] != "ok") continue;
    const double th = NumOr(f[c.theta], NAN);
    for (const auto& [cls, col] : std::vector<std::pair<std::string, int>>{{"pillar", c.pillar}, {"trailing", c.trailing},
                                                                           {"leading", c.leading}, {"opposite", c.opposite},
                                                                           {"other", c.other}, {"wall", c.wall},
                                                                           {"failed vehicle down", c.down}})
      if (NumOr(f[col], 0) > 0) p.rings[ring].marks.push_back({th, cls});
  }
  return render::PlotRegions(panels, png);
}
}  // namespace

SweepResult RunSweep(const SweepDefinition& d, const SweepOptions& o) {
  SweepResult res;
  int rank = 0, ranks = 1;
  const int env_ranks = EnvInt("OMPI_COMM_WORLD_SIZE", EnvInt("PMI_SIZE", 1));
#ifdef RAVEN_HAVE_MPI
  bool mpi = false;
  if (env_ranks > 1) {
    int inited = 0;
    MPI_Initialized(&inited);
    if (!inited) {
      int provided = 0;
      MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
    }
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &ranks);
    mpi = ranks > 1;
  }
  struct Finalize {
    bool on;
    ~Finalize() {
      int fin = 0;
      MPI_Finalized(&fin);
      if (on && !fin) MPI_Finalize();
    }
  } finalize{env_ranks > 1};
#else
  if (env_ranks > 1) {
    const int r = EnvInt("OMPI_COMM_WORLD_RANK", EnvInt("PMI_RANK", 0));
    if (r != 0) {
      res.is_rank0 = false;
      return res;  // rank 0 runs the whole sweep
    }
    std::fprintf(stderr, "raven sweep: this build has no MPI; started under mpirun with %d ranks, rank 0 runs the whole "
                         "sweep on this machine's cores and the other ranks exit\n", env_ranks);
  }
#endif
  res.is_rank0 = rank == 0;
  res.total = d.size();
  const std::string dir = o.out_dir;
  const std::string journal_path = dir + "/runs.journal";
  const size_t ncols = RunColumns(d).size();

  // Rank 0 checks the folder and the grid and says which indices are left.
  std::string abort_msg;
  bool scenario_error = false;  // abort_msg is already "file:line:col: error: ..."
  std::vector<long long> pending;
  std::map<long long, SweepRow> done;
  FILE* journal = nullptr;
  if (rank == 0) {
    try {
      std::error_code ec;
      fs::create_directories(dir, ec);
      if (!fs::is_directory(dir)) throw std::runtime_error("--out: cannot create the folder " + dir);
      const bool has_journal = fs::exists(journal_path);
      const std::string def_path = dir + "/sweep.json";
      nlohmann::json def = d.to_json();
      def["build"] = BuildHash();
      if (has_journal && !o.resume)
        throw std::runtime_error("--out: " + dir + " already holds a sweep; add --resume to finish it, or choose another --out");
      if (o.resume && has_journal) {
        std::ifstream in(def_path);
        nlohmann::json old;
        try {
          in >> old;
        } catch (const std::exception&) {
          throw std::runtime_error("--resume: " + def_path + " is missing or unreadable");
        }
        for (const char* k : {"world_hash", "theta_fail_rad", "severity", "combos", "sets", "seeds", "seed", "after_failure_s"})
          if (old.value(k, nlohmann::json()) != def[k])
            throw std::runtime_error(std::string("--resume: ") + k + " differs from the sweep in " + dir +
                                     " (see its sweep.json); give the same grid, or choose another --out");
        if (old.value("build", "") != def["build"])
          throw std::runtime_error("--resume: " + dir + " was started by build " + old.value("build", "?") +
                                   ", this is build " + BuildHash() + "; rows of two builds would be mixed");
      }
      // --theta-fail moves the first failure's phase: it must not be at a time.
      if (!d.theta_rad.empty()) {
        YAML::Node root;
        try {
          root = YAML::Load(d.world_text);
        } catch (const YAML::Exception&) {
          // ParseScenario below reports the syntax error with its position.
        }
        if (root.IsMap() && root["failures"] && root["failures"].IsSequence() && root["failures"].size() > 0 &&
            root["failures"][0].IsMap() && root["failures"][0]["time"]) {
          const YAML::Mark m = root["failures"][0]["time"].Mark();
          throw ScenarioError(d.world_path + ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1) +
                              ": error: failures.0.time: --theta-fail needs the first failure at a phase; write "
                              "phase: instead of time:");
        }
      }
      // Every distinct point apart from theta is parsed and compiled now:
      // a bad --set value fails before any mission is flown.
      {
        std::set<std::vector<int>> checked;
        const long long stride = std::max<long long>(1, static_cast<long long>(d.theta_rad.size()));
        for (long long i = 0; i < d.size(); i += stride) {
          const SweepPoint p = DecodePoint(d, i);
          std::vector<int> k{p.severity, p.combo};
          k.insert(k.end(), p.sets.begin(), p.sets.end());
          if (!checked.insert(k).second) continue;
          const WorldSpec spec = PointSpec(d, p);
          if (!d.theta_rad.empty() && (spec.failures.empty() || std::isnan(spec.failures[0].phase_rad)))
            throw ScenarioError(d.world_path + ": error: failures: --theta-fail needs the first failure at a phase");
          if (!d.severity.empty() && spec.failures.empty())
            throw ScenarioError(d.world_path + ": error: failures: --severity needs a failure in the scenario");
          if (!d.combos.empty() && !spec.formation.enabled)
            throw ScenarioError(d.world_path + ": error: formation: --combos needs a scenario with a formation");
          Simulation check(spec);
        }
      }
      if (o.resume && has_journal) {
        Journal j = ReadJournal(journal_path, d);
        for (auto& r : j.rows) done.emplace(r.index, std::move(r));
        WriteTextAtomic(journal_path, j.text.empty() ? std::string(kJournalHeader) + "\n" : j.text);  // drops a torn line
      } else {
        engine::WriteJsonAtomic(def_path, def);
        WriteTextAtomic(journal_path, std::string(kJournalHeader) + " " + d.world_hash() + "\n");
      }
      for (long long i = 0; i < d.size(); ++i)
        if (!done.count(i)) pending.push_back(i);
      journal = std::fopen(journal_path.c_str(), "ab");
      if (!journal) throw std::runtime_error("--out: cannot append to " + journal_path);
    } catch (const ScenarioError& e) {
      abort_msg = e.what();
      scenario_error = true;
    } catch (const std::exception& e) {
      abort_msg = e.what();
      if (abort_msg.empty()) abort_msg = "sweep setup failed";
    }
  }
#ifdef RAVEN_HAVE_MPI
  if (mpi) {
    int bad = abort_msg.empty() ? 0 : 1;
    MPI_Bcast(&bad, 1, MPI_INT, 0, MPI_COMM_WORLD);
    if (bad) {
      if (rank != 0) {
        res.status = 2;
        return res;
      }
    } else {
      long long n = static_cast<long long>(pending.size());
      MPI_Bcast(&n, 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD);
      pending.resize(n);
      if (n) MPI_Bcast(pending.data(), static_cast<int>(n), MPI_LONG_LONG, 0, MPI_COMM_WORLD);
    }
  }
#endif
  if (!abort_msg.empty()) {
    if (journal) std::fclose(journal);
    if (scenario_error) throw ScenarioError(abort_msg);
    throw std::runtime_error(abort_msg);
  }
  res.reused = static_cast<long long>(done.size());

  // This rank's share: every ranks-th pending index.
  std::vector<long long> share;
  for (size_t k = rank; k < pending.size(); k += ranks) share.push_back(pending[k]);
  int local_ranks = std::max(1, EnvInt("OMPI_COMM_WORLD_LOCAL_SIZE", 1));
  if (ranks == 1) local_ranks = 1;
  int jobs = o.jobs > 0 ? o.jobs : std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / local_ranks);
  jobs = std::max(1, std::min<int>(jobs, std::max<size_t>(1, share.size())));

  std::mutex mu;
  std::condition_variable cv;
  std::deque<SweepRow> queue;
  std::atomic<size_t> next{0};
  std::atomic<int> running{jobs};
  std::vector<std::thread> threads;
  for (int t = 0; t < jobs; ++t)
    threads.emplace_back([&] {
      for (size_t k; (k = next.fetch_add(1)) < share.size();) {
        SweepRow r = RunPoint(d, share[k]);
        std::lock_guard<std::mutex> lock(mu);
        queue.push_back(std::move(r));
        cv.notify_one();
      }
      --running;
      cv.notify_one();
    });

  Progress progress(static_cast<long long>(pending.size()), o.progress && rank == 0);
  long long arrived = 0;
  auto record = [&](SweepRow r) {
    // Rank 0: the row goes to the journal at once (a killed sweep keeps it).
    const std::string line = JournalLine(r);
    std::fwrite(line.data(), 1, line.size(), journal);
    std::fflush(journal);
    res.simulated_s += NumOr(r.fields[ncols - 2], 0);
    ++arrived;
    done[r.index] = std::move(r);
    progress.update(arrived);
  };
  int remote_done = 0;
  for (;;) {
    std::deque<SweepRow> got;
    bool local_finished = false;
    {
      std::unique_lock<std::mutex> lock(mu);
      cv.wait_for(lock, std::chrono::milliseconds(ranks > 1 ? 2 : 200), [&] { return !queue.empty() || running == 0; });
      got.swap(queue);
      local_finished = running == 0 && queue.empty();
    }
    for (auto& r : got) {
      if (rank == 0) {
        record(std::move(r));
      } else {
#ifdef RAVEN_HAVE_MPI
        const std::string line = JournalLine(r);
        MPI_Send(line.data(), static_cast<int>(line.size()), MPI_CHAR, 0, kTagRow, MPI_COMM_WORLD);
#endif
      }
    }
#ifdef RAVEN_HAVE_MPI
    if (mpi && rank == 0) {
      for (;;) {
        int flag = 0;
        MPI_Status st;
        MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
        if (!flag) break;
        int len = 0;
        MPI_Get_count(&st, MPI_CHAR, &len);
        std::string buf(len, '\0');
        MPI_Recv(buf.data(), len, MPI_CHAR, st.MPI_SOURCE, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        if (st.MPI_TAG == kTagDone) {
          ++remote_done;
        } else {
          std::string line = buf;
          while (!line.empty() && line.back() == '\n') line.pop_back();
          record(ParseJournalLine(line, ncols, d.size(), "row from rank " + std::to_string(st.MPI_SOURCE)));
        }
      }
    }
    if (mpi && rank != 0 && local_finished) {
      MPI_Send(nullptr, 0, MPI_CHAR, 0, kTagDone, MPI_COMM_WORLD);
      break;
    }
#endif
    if (local_finished && remote_done == ranks - 1) break;
  }
  for (auto& t : threads) t.join();
  res.ran = arrived;
  progress.finish(arrived);

  if (rank == 0) {
    std::fclose(journal);
    res.wall_s = progress.Elapsed();
    // The final files: every row sorted by index.
    std::vector<SweepRow> rows;
    rows.reserve(done.size());
    for (auto& kv : done) rows.push_back(kv.second);
    std::string runs = CsvLine(RunColumns(d)) + "\n", timing = "index,wall_s\n";
    const Cols c = FindCols(RunColumns(d));
    for (const auto& r : rows) {
      runs += CsvLine(r.fields) + "\n";
      timing += std::to_string(r.index) + "," + Fmt(r.wall_s, "%.6f") + "\n";
      if (r.fields[c.status] != "ok") {
        ++res.failed;
        res.failures.push_back(std::to_string(r.index) + ": " + r.fields[c.status] + ": " + r.fields[c.status + 1]);
      }
    }
    WriteTextAtomic(dir + "/runs.csv", runs);
    WriteTextAtomic(dir + "/timing.csv", timing);
    const RegionTable reg = ComputeRegions(d, rows);
    WriteTextAtomic(dir + "/regions.csv", reg.csv);
    WriteTextAtomic(dir + "/regions.md", reg.markdown);
    res.regions_md = reg.markdown;
    nlohmann::json sj;
    sj["build"] = BuildHash();
    sj["world"] = d.world_path;
    sj["world_hash"] = d.world_hash();
    sj["missions"] = res.total;
    sj["ran_now"] = res.ran;
    sj["reused"] = res.reused;
    sj["failed"] = res.failed;
    sj["failures"] = res.failures;
    sj["ranks"] = ranks;
    sj["threads_per_rank"] = jobs;
    sj["wall_s"] = res.wall_s;
    sj["missions_per_s"] = res.wall_s > 0 ? res.ran / res.wall_s : 0.0;
    sj["simulated_s"] = res.simulated_s;
    sj["realtime_factor"] = res.wall_s > 0 ? res.simulated_s / res.wall_s : 0.0;
    sj["regions"] = reg.json;
    engine::WriteJsonAtomic(dir + "/summary.json", sj);
    if (o.plots && !d.theta_rad.empty()) {
      try {
        res.plot = PlotRegionsFigure(d, rows, dir + "/regions.png");
      } catch (const std::exception& e) {
        res.plot_error = e.what();
      }
    }
    res.status = res.failed ? 1 : 0;
  }
#ifdef RAVEN_HAVE_MPI
  if (mpi) MPI_Bcast(&res.status, 1, MPI_INT, 0, MPI_COMM_WORLD);
#endif
  return res;
}

SweepRow RerunPoint(const std::string& dir, long long index, const std::string& out_dir,
                    std::vector<std::string>* recorded, SweepDefinition* def_out) {
  std::ifstream in(dir + "/sweep.json");
  if (!in) throw std::runtime_error("--sweep-point: " + dir + "/sweep.json is missing: not a sweep folder");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const std::exception& e) {
    throw std::runtime_error("--sweep-point: " + dir + "/sweep.json: " + e.what());
  }
  const SweepDefinition d = SweepDefinition::FromJson(j);
  if (index < 0 || index >= d.size())
    throw std::runtime_error("--sweep-point: index " + std::to_string(index) + " is outside 0.." +
                             std::to_string(d.size() - 1));
  if (def_out) *def_out = d;
  RunOptions ro;
  ro.out_dir = out_dir;
  const SweepRow row = RunPoint(d, index, ro);
  if (recorded) {
    recorded->clear();
    const Journal jr = ReadJournal(dir + "/runs.journal", d);
    for (const auto& r : jr.rows)
      if (r.index == index) *recorded = r.fields;
  }
  return row;
}

}  // namespace raven::worlds
