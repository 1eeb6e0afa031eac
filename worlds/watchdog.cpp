#include "worlds/watchdog.h"

#include <cmath>
#include <cstdio>

#include "worlds/simulation.h"

namespace raven::worlds {
namespace {

// Records the first bad entry of a vector or matrix as name(i) / name(i,j).
struct Checker {
  const Simulation& sim;
  std::optional<Fault>& out;
  int vehicle;

  bool bad(double v, double bound) const { return !std::isfinite(v) || std::abs(v) > bound; }
  void hit(const std::string& variable, double v, double bound) const {
    Fault f;
    f.vehicle = vehicle;
    f.vehicle_name = sim.spec().vehicles[vehicle].name;
    f.variable = variable;
    f.value = v;
    f.bound = std::isfinite(v) ? bound : INFINITY;
    f.t_s = sim.time_s();
    f.step = std::llround(sim.time_s() / sim.spec().dt_s);
    out = f;
  }
  // Named entries (x, y, z or T1..T4).
  template <typename Vec>
  bool named(const std::string& what, const Vec& v, const char* const* names, double bound) const {
    for (int i = 0; i < v.size(); ++i)
      if (bad(v[i], bound)) {
        hit(what + "." + names[i], v[i], bound);
        return true;
      }
    return false;
  }
  bool matrix(const std::string& what, const Eigen::MatrixXd& m, double bound) const {
    for (Eigen::Index c = 0; c < m.cols(); ++c)
      for (Eigen::Index r = 0; r < m.rows(); ++r)
        if (bad(m(r, c), bound)) {
          hit(what + (m.cols() == 1 ? "(" + std::to_string(r) + ")"
                                    : "(" + std::to_string(r) + "," + std::to_string(c) + ")"),
              m(r, c), bound);
          return true;
        }
    return false;
  }
};

const char* const kXyz[] = {"x", "y", "z"};
const char* const kXyzw[] = {"x", "y", "z", "w"};
const char* const kRotors[] = {"T1", "T2", "T3", "T4"};

}  // namespace

std::string Fault::describe() const {
  char buf[160];
  std::snprintf(buf, sizeof buf, " at t = %.4f s (step %lld)", t_s, step);
  std::string s = "vehicle " + vehicle_name + ": " + variable + " = " + NumberJson(value).dump();
  if (std::isfinite(value)) {
    char b[64];
    std::snprintf(b, sizeof b, " beyond the bound %g", bound);
    s += b;
  }
  return s + buf;
}

std::optional<Fault> CheckState(const Simulation& sim, const WatchBounds& b) {
  std::optional<Fault> out;
  for (int i = 0; i < sim.num_vehicles() && !out; ++i) {
    const Checker c{sim, out, i};
    const engine::BodyState s = sim.vehicle_state(i);
    const vehicles::RotorSetState& r = sim.rotor_state(i);
    if (c.named("position", s.p_WB, kXyz, b.position_m) || c.named("velocity", s.v_WB_W, kXyz, b.velocity_mps) ||
        c.named("angular_velocity", s.w_WB_W, kXyz, b.rate_radps) ||
        c.named("attitude", s.q_WB.coeffs(), kXyzw, 1.5) ||
        c.named("rotor_thrust", r.thrust_N, kRotors, b.thrust_N) ||
        c.named("rotor_speed", r.speed_radps, kRotors, 10.0 * b.thrust_N) ||
        c.named("rotor_command", sim.rotor_command(i), kRotors, b.thrust_N))
      break;
    const vehicles::InnerLoopState* ls = sim.inner_state(i);
    if (!ls) continue;
    const control::AdaptiveState& a = ls->law;
    const double p = b.parameter;
    if (c.matrix("controller.theta_hat", a.theta_hat, p) || c.matrix("controller.Lambda_hat", a.Lambda_hat, p) ||
        c.matrix("controller.x_m", a.x_m, p) || c.matrix("controller.Gamma", a.Gamma, p) ||
        c.matrix("controller.x_f", a.x_f, p) || c.matrix("controller.u_f", a.u_f, p) ||
        c.matrix("controller.r_f", a.r_f, p) || c.matrix("controller.phi_f", a.phi_f, p) ||
        c.matrix("controller.x", ls->x, p) || c.matrix("controller.u", ls->u, p))
      break;
  }
  return out;
}

void ApplyInjections(Simulation& sim) {
  const WorldSpec& w = sim.spec();
  if (w.inject.empty()) return;
  const long long now = std::llround(sim.time_s() / w.dt_s);
  for (const InjectSpec& in : w.inject) {
    if (std::llround(in.time_s / w.dt_s) != now) continue;
    if (in.into == "force") {
      sim.inject_force(in.vehicle, Eigen::Vector3d(0.0, 0.0, NAN));
    } else if (vehicles::InnerLoopState* s = sim.mutable_inner_state(in.vehicle)) {
      // An adaptive parameter if the law has any, else the reference model.
      if (s->law.theta_hat.size() > 0) s->law.theta_hat(0, 0) = NAN;
      else if (s->law.x_m.size() > 0) s->law.x_m[0] = NAN;
      else s->u[0] = NAN;
    }
  }
}

nlohmann::json NumberJson(double v) {
  if (std::isfinite(v)) return v;
  return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
}

nlohmann::json FaultJson(const Fault& f, const RunSummary& run, const std::vector<std::string>& columns,
                         const std::vector<std::vector<double>>& rows) {
  nlohmann::json j;
  j["vehicle"] = f.vehicle_name;
  j["vehicle_index"] = f.vehicle;
  j["variable"] = f.variable;
  j["value"] = NumberJson(f.value);
  j["bound"] = NumberJson(f.bound);
  j["t_s"] = f.t_s;
  j["step"] = f.step;
  j["diagnosis"] = f.describe();
  if (columns.empty()) return j;
  j["seed"] = run.seed;
  j["scenario"] = run.scenario;
  j["source"] = run.source;
  j["scenario_hash"] = run.scenario_hash;
  j["build"] = run.build;
  j["columns"] = columns;
  nlohmann::json states = nlohmann::json::array();
  for (const auto& r : rows) {
    nlohmann::json row = nlohmann::json::array();
    for (double v : r) row.push_back(NumberJson(v));
    states.push_back(row);
  }
  j["last_states"] = states;  // the last logged rows, oldest first; the last is the state at the fault
  return j;
}

}  // namespace raven::worlds
