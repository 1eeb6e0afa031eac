#include "worlds/experiments/compare.h"

#include "engine/format.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace raven::worlds {
namespace {

struct Row {
  const char* name;
  const char* unit;
  double (*get)(const RunSummary&, int);
};

const FlightMetrics& F(const RunSummary& s, int v) { return s.vehicles[v].flight; }

const std::vector<Row>& Rows() {
  static const std::vector<Row> rows = {
      {"crashed", "0/1", [](const RunSummary& s, int v) { return s.vehicles[v].crashed ? 1.0 : 0.0; }},
      {"max roll after failure", "deg", [](const RunSummary& s, int v) { return F(s, v).max_roll_after_deg; }},
      {"max pitch after failure", "deg", [](const RunSummary& s, int v) { return F(s, v).max_pitch_after_deg; }},
      {"departure radius", "m", [](const RunSummary& s, int v) { return F(s, v).departure_radius_m; }},
      {"return within 15 cm", "s", [](const RunSummary& s, int v) { return F(s, v).return_time_s; }},
      {"altitude drop", "m", [](const RunSummary& s, int v) { return F(s, v).altitude_drop_m; }},
      {"error norm before failure", "m s^0.5", [](const RunSummary& s, int v) { return F(s, v).error_before; }},
      {"error norm transient", "m s^0.5", [](const RunSummary& s, int v) { return F(s, v).error_transient; }},
      {"error norm after", "m s^0.5", [](const RunSummary& s, int v) { return F(s, v).error_after; }},
      {"error norm total", "m s^0.5", [](const RunSummary& s, int v) { return F(s, v).error_total; }},
      {"rise time up", "s", [](const RunSummary& s, int v) { return F(s, v).rise_up_s; }},
      {"rise time down", "s", [](const RunSummary& s, int v) { return F(s, v).rise_down_s; }},
      {"overshoot up", "%", [](const RunSummary& s, int v) { return F(s, v).overshoot_up_pct; }},
      {"overshoot down", "%", [](const RunSummary& s, int v) { return F(s, v).overshoot_down_pct; }},
      {"time at actuator limits", "s", [](const RunSummary& s, int v) { return F(s, v).saturated_s; }},
      {"control power at 10 Hz", "N^2", [](const RunSummary& s, int v) { return F(s, v).power_10hz; }},
      {"health estimate (final)", "-", [](const RunSummary& s, int v) { return F(s, v).lambda_hat_final; }},
      {"true health (final)", "-", [](const RunSummary& s, int v) { return F(s, v).lambda_true_final; }},
  };
  return rows;
}

std::string Cell(double x) {
  if (!std::isfinite(x)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", x);
  return b;
}

}  // namespace

CompareResult RunCompare(const std::string& world, const CompareOptions& opts) {
  CompareResult r;
  // Every variant is parsed and compiled first: bad input fails before any run.
  std::vector<WorldSpec> specs;
  const std::vector<std::string> outers = opts.outer.empty() ? std::vector<std::string>{""} : opts.outer;
  for (const std::string& law : opts.inner) {
    for (const std::string& outer : outers) {
      WorldSpec probe = LoadScenario(world, opts.sets);
      std::vector<std::string> sets = opts.sets;
      // A formation world lists one prototype vehicle or one per slot.
      for (int i = 0; i < probe.listed_vehicles; ++i)
        sets.push_back("vehicles." + std::to_string(i) + ".controller.type=" + law);
      if (!outer.empty()) {
        if (!probe.formation.enabled) throw ScenarioError(world + ": error: --outer needs a scenario with a formation");
        sets.push_back(std::string("formation.adaptive=") + (outer == "adaptive" ? "true" : "false"));
      }
      WorldSpec spec = LoadScenario(world, sets);
      if (opts.seed >= 0) spec.seed = static_cast<uint64_t>(opts.seed);
      Simulation check(spec);  // compiles the inner loops: errors surface here
      specs.push_back(spec);
      r.labels.push_back(outer.empty() ? law : law + "/" + outer);
    }
  }
  r.scenario = specs.front().name;
  // The tabulated vehicle: the first one with a failure, else the first.
  if (!specs.front().failures.empty()) r.vehicle = specs.front().failures.front().vehicle;
  for (size_t k = 0; k < specs.size(); ++k) {
    if (opts.progress) std::fprintf(stderr, "compare: flying %s with %s\n", r.scenario.c_str(), r.labels[k].c_str());
    Simulation sim(specs[k]);
    RunOptions ro;
    ro.progress = opts.progress;
    if (opts.make_observer) ro.observer = opts.make_observer(k, specs[k], r.labels[k]);
    ro.scenario_path = world;
    if (!opts.out_dir.empty()) {
      std::string sub = r.labels[k];
      std::replace(sub.begin(), sub.end(), '/', '-');
      ro.out_dir = opts.out_dir + "/" + sub;
    }
    r.runs.push_back(sim.run(ro));
  }
  if (!opts.out_dir.empty()) {
    std::ofstream(opts.out_dir + "/compare.md") << CompareMarkdown(r);
    std::ofstream(opts.out_dir + "/compare.csv") << CompareCsv(r);
  }
  return r;
}


std::string SwarmMarkdown(const CompareResult& r) {
  std::ostringstream o;
  const RunSummary& ref = r.runs.front();
  o << "| " << r.scenario << " (inner/outer) | tracking error (norm.) | formation error (norm.) | d_min [m] | "
       "departure radius [m] | vehicle collisions | obstacle collisions | failed vehicle crashed | collisions by class |\n";
  o << "|---|---:|---:|---:|---:|---:|---:|---|---|\n";
  for (size_t k = 0; k < r.runs.size(); ++k) {
    const SwarmMetrics& m = r.runs[k].swarm;
    std::string classes;
    for (const auto& [cls, n] : m.collisions) classes += (classes.empty() ? "" : ", ") + cls + " " + std::to_string(n);
    const int fv = std::max(0, m.failed_vehicle);
    o << "| " << r.labels[k] << " | " << Cell(m.tracking_error / ref.swarm.tracking_error) << " | "
      << Cell(m.formation_error / ref.swarm.formation_error) << " | " << Cell(m.d_min_m) << " | "
      << Cell(m.departure_radius_m) << " | "
      << m.vehicle_collisions << " | " << m.obstacle_collisions << " | "
      << (r.runs[k].vehicles[fv].crashed ? "yes" : "no") << " | " << (classes.empty() ? "-" : classes) << " |\n";
  }
  o << "\nNormalised by the first run (" << r.labels.front() << "): tracking error "
    << Cell(ref.swarm.tracking_error) << " m s^0.5, formation error " << Cell(ref.swarm.formation_error)
    << " rad s^0.5.\n";
  return o.str();
}

std::string CompareMarkdown(const CompareResult& r) {
  if (!r.runs.empty() && r.runs.front().swarm.enabled) return SwarmMarkdown(r);
  std::ostringstream o;
  o << "| " << r.scenario << " (" << r.runs.front().vehicles[r.vehicle].name << ") | unit |";
  for (const auto& l : r.labels) o << " " << l << " |";
  o << "\n|---|---|";
  for (size_t k = 0; k < r.labels.size(); ++k) o << "---:|";
  o << "\n";
  for (const Row& row : Rows()) {
    o << "| " << row.name << " | " << row.unit << " |";
    for (const auto& run : r.runs) o << " " << Cell(row.get(run, r.vehicle)) << " |";
    o << "\n";
  }
  return o.str();
}

std::string CompareCsv(const CompareResult& r) {
  std::ostringstream o;
  if (!r.runs.empty() && r.runs.front().swarm.enabled) {
    o << "run,tracking_error,formation_error,tracking_error_norm,formation_error_norm,d_min_m,vehicle_collisions,"
         "obstacle_collisions,failed_crashed\n";
    const SwarmMetrics& ref = r.runs.front().swarm;
    for (size_t k = 0; k < r.runs.size(); ++k) {
      const SwarmMetrics& m = r.runs[k].swarm;
      o << r.labels[k] << "," << m.tracking_error << "," << m.formation_error << ","
        << m.tracking_error / ref.tracking_error << "," << m.formation_error / ref.formation_error << ","
        << m.d_min_m << "," << m.vehicle_collisions << "," << m.obstacle_collisions << ","
        << (r.runs[k].vehicles[std::max(0, m.failed_vehicle)].crashed ? 1 : 0) << "\n";
    }
    return o.str();
  }
  o << "figure,unit";
  for (const auto& l : r.labels) o << "," << l;
  o << "\n";
  for (const Row& row : Rows()) {
    o << row.name << "," << row.unit;
    for (const auto& run : r.runs) {
      const double x = row.get(run, r.vehicle);
      o << ",";
      if (std::isfinite(x)) o << x;
    }
    o << "\n";
  }
  return o.str();
}

}  // namespace raven::worlds
