// One grid point flown as a mission, and the re-run of a row of a sweep
// folder (raven run --sweep-point).
#include "worlds/experiments/sweep_point.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "engine/log.h"
#include "worlds/experiments/internal/sweep_format.h"
#include "worlds/experiments/internal/sweep_journal.h"

namespace raven::worlds {
using internal::Fmt;
namespace {

// The row's first fields: the point's coordinates and seeds.
std::vector<std::string> CoordinateFields(const SweepDefinition& d, const SweepPoint& p) {
  std::vector<std::string> f;
  f.push_back(std::to_string(p.index));
  f.push_back(p.theta >= 0 ? Fmt(d.theta_rad[p.theta]) : "");
  f.push_back(p.severity >= 0 ? Fmt(d.severity[p.severity]) : "");
  f.push_back(p.combo >= 0 ? d.combos[p.combo].label : "");
  for (size_t a = 0; a < d.sets.size(); ++a) f.push_back(d.sets[a].values[p.sets[a]]);
  f.push_back(std::to_string(p.seed_rep));
  f.push_back(std::to_string(p.mission_seed));
  return f;
}

// Collisions of the named classes.
int ClassCount(const SwarmMetrics& w, std::initializer_list<const char*> names) {
  int n = 0;
  for (const char* k : names) {
    const auto it = w.collisions.find(k);
    if (it != w.collisions.end()) n += it->second;
  }
  return n;
}

// Why a mission is a numerical failure ("" if it is not): a state that left
// the finite numbers is not a result.
std::string NumericalFault(const RunSummary& s, uint64_t seed) {
  const SwarmMetrics& w = s.swarm;
  std::string bad;
  if (s.fault) bad = s.fault->describe() + " (seed " + std::to_string(seed) + ")";
  for (const auto& v : s.vehicles)
    if (bad.empty() && !v.final_position_m.allFinite())
      bad = "vehicle " + v.name + " position is not finite at the end";
  if (bad.empty() && (!std::isfinite(w.tracking_error) || !std::isfinite(w.formation_error)))
    bad = "tracking or formation error is not finite";
  return bad;
}

// The row's fields from status on, from a flown mission.
void AppendOutcome(const RunSummary& s, uint64_t seed, std::vector<std::string>* out) {
  const SwarmMetrics& w = s.swarm;
  double first_collision = NAN;
  for (const auto& e : s.events)
    if (e.kind == "collision") {
      first_collision = e.t_s;
      break;
    }
  int total = 0;
  for (const auto& kv : w.collisions) total += kv.second;
  const std::string bad = NumericalFault(s, seed);
  // Down: crashed, or resting on the floor under a flight command
  // (worlds/sim/crashes.cpp), not only the crash flag.
  const bool down = w.failed_vehicle >= 0 && s.vehicles[w.failed_vehicle].down;
  std::vector<std::string>& f = *out;
  f.push_back(bad.empty() ? "ok" : "numerical");
  f.push_back(bad);
  f.push_back(Fmt(w.failure_time_s));
  if (!bad.empty()) {
    // A mission the watchdog stopped has no figures: its partial counts and
    // errors would read as results. Where it stopped and its hash remain.
    for (int k = 0; k < 17; ++k) f.push_back("");
    f.push_back(Fmt(s.simulated_s));
    f.push_back(s.state_hash);
    return;
  }
  f.push_back(down ? "1" : "0");
  f.push_back(std::to_string(total));
  f.push_back(std::to_string(w.vehicle_collisions));
  f.push_back(std::to_string(w.obstacle_collisions));
  f.push_back(std::to_string(ClassCount(w, {"pillar"})));
  f.push_back(std::to_string(ClassCount(w, {"trailing"})));
  f.push_back(std::to_string(ClassCount(w, {"leading"})));
  f.push_back(std::to_string(ClassCount(w, {"opposite"})));
  f.push_back(std::to_string(ClassCount(w, {"other", "other-pillar", "other-wall", "other-floor"})));
  f.push_back(std::to_string(ClassCount(w, {"wall"})));
  f.push_back(Fmt(first_collision));
  f.push_back(Fmt(w.d_min_m));
  f.push_back(Fmt(w.d_min_time_s));
  f.push_back(Fmt(w.tracking_error));
  f.push_back(Fmt(w.phase_tracking_error));
  f.push_back(Fmt(w.formation_error));
  f.push_back(Fmt(w.departure_radius_m));
  f.push_back(Fmt(s.simulated_s));
  f.push_back(s.state_hash);
}

}  // namespace

void AttachControllers(const SweepDefinition& d, long long index, Simulation& sim) {
  const SweepPoint p = DecodePoint(d, index);
  if (p.combo < 0 || !d.combos[p.combo].user) return;
  const SweepCombo& c = d.combos[p.combo];
  const auto it = d.controllers.find(c.inner);
  if (it == d.controllers.end())
    throw std::runtime_error(
        "combination '" + c.label + "' flies '" + c.inner +
        "', a controller of yours: give it again (raven.sweep(..., inner=...)) to fly this mission");
  for (int i = 0; i < sim.num_vehicles(); ++i) sim.set_controller(i, it->second.level, it->second.make(i));
}

SweepRow RunPoint(const SweepDefinition& d, long long index, const RunOptions& extra) {
  const auto t0 = std::chrono::steady_clock::now();
  SweepRow row;
  try {
    WorldSpec spec = PointSpec(d, DecodePoint(d, index));
    if (!extra.out_dir.empty()) spec.outputs.timeseries = spec.outputs.summary = true;
    Simulation sim(spec);
    AttachControllers(d, index, sim);
    RunOptions ro = extra;
    ro.stop_after_failure_s = d.after_failure_s;
    ro.progress = false;
    ro.scenario_path = d.world_path;
    const RunSummary s = sim.run(ro);
    row = OutcomeRow(d, index, s, spec.seed);
  } catch (const engine::WriteError&) {
    throw;  // an output not written (extra.out_dir) is the command's failure, not the mission's row
  } catch (const std::exception& e) {
    row = ErrorRow(d, index, e.what());
  }
  row.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return row;
}

SweepRow OutcomeRow(const SweepDefinition& d, long long index, const RunSummary& s, uint64_t seed) {
  SweepRow row;
  row.index = index;
  row.fields = CoordinateFields(d, DecodePoint(d, index));
  AppendOutcome(s, seed, &row.fields);
  row.fields.resize(RunColumns(d).size());
  return row;
}

std::vector<std::string> PointCoordinates(const SweepDefinition& d, long long index) {
  return CoordinateFields(d, DecodePoint(d, index));
}

SweepRow ErrorRow(const SweepDefinition& d, long long index, std::string why) {
  SweepRow row;
  row.index = index;
  row.fields = CoordinateFields(d, DecodePoint(d, index));
  std::replace(why.begin(), why.end(), '\n', ' ');
  row.fields.push_back("error");
  row.fields.push_back(why);
  row.fields.resize(RunColumns(d).size());
  return row;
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
    const internal::Journal jr = internal::ReadJournal(dir + "/runs.journal", d);
    for (const auto& r : jr.rows)
      if (r.index == index) *recorded = r.fields;
  }
  return row;
}

}  // namespace raven::worlds
