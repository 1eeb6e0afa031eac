#include "formation/circle.h"
#include "formation/internal/bad_field.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace raven::formation {

namespace {

constexpr double kTwoPi = 2.0 * M_PI;

using internal::Bad;
using internal::Num;

}  // namespace

double Wrap(double a) {
  // (-pi, pi]: pi maps to pi, -pi maps to pi.
  double y = std::fmod(M_PI - a, kTwoPi);
  if (y < 0.0) y += kTwoPi;
  return M_PI - y;
}

double Phase(const Eigen::Vector3d& p_W) { return std::atan2(p_W.y(), p_W.x()); }

Eigen::VectorXd PhaseFormationErrors(const Eigen::VectorXd& theta) {
  const Eigen::Index N = theta.size();
  if (N < 2) throw std::invalid_argument("PhaseFormationErrors: need at least 2 phases");
  Eigen::VectorXd e(N);
  for (Eigen::Index i = 0; i < N; ++i)
    e[i] = Wrap(theta[i] - theta[(i + 1) % N] + kTwoPi / static_cast<double>(N));  // (6.10)
  return e;
}

double PhaseBias(const Eigen::VectorXd& a, double chart) {
  if (a.size() < 1) throw std::invalid_argument("PhaseBias: need at least one angle");
  double lo = M_PI, hi = -M_PI;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    const double d = Wrap(a[i] - chart);
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
  return Wrap(chart + 0.5 * (lo + hi));  // (6.14) as a min-max, see README
}

void CircleConfig::validate() const {
  if (N < 2) Bad("N", "need at least 2 vehicles, got " + std::to_string(N));
  if (!(radius_m > 0.0) || !std::isfinite(radius_m)) Bad("radius_m", "must be > 0, got " + Num(radius_m));
  if (!std::isfinite(height_m)) Bad("height_m", "must be finite, got " + Num(height_m));
  if (!std::isfinite(omega_radps)) Bad("omega_radps", "must be finite, got " + Num(omega_radps));
  if (!(alpha > 0.0) || !std::isfinite(alpha)) Bad("alpha", "must be > 0, got " + Num(alpha));
  if (!(beta >= 0.0) || !std::isfinite(beta)) Bad("beta", "must be >= 0, got " + Num(beta));
  if (!(theta_max_rad >= 0.0) || !(theta_max_rad <= M_PI))
    Bad("theta_max_rad", "must be in [0, pi], got " + Num(theta_max_rad));
  if (Q.size() != 0 && Q.size() != N)
    Bad("Q", "must be empty or have N = " + std::to_string(N) + " entries, got " + std::to_string(Q.size()));
  for (Eigen::Index i = 0; i < Q.size(); ++i)
    if (!(Q[i] >= 0.0) || !std::isfinite(Q[i]))
      Bad("Q", "weight " + std::to_string(i) + " must be >= 0, got " + Num(Q[i]));
}

CircleState MakeCircleState(const CircleConfig& cfg, double eta0_s) {
  cfg.validate();
  CircleState s;
  s.eta = eta0_s;
  return s;
}

void CircleSlots::validate(int N) const {
  if (phase_rad.size() != 0 && phase_rad.size() != N)
    Bad("slots.phase_rad", "must be empty or have N = " + std::to_string(N) + " entries, got " +
                               std::to_string(phase_rad.size()));
  for (Eigen::Index i = 0; i < phase_rad.size(); ++i)
    if (!std::isfinite(phase_rad[i])) Bad("slots.phase_rad", "entry " + std::to_string(i) + " is not finite");
  if (radius_m.size() != 0 && radius_m.size() != N)
    Bad("slots.radius_m", "must be empty or have N = " + std::to_string(N) + " entries, got " +
                              std::to_string(radius_m.size()));
  for (Eigen::Index i = 0; i < radius_m.size(); ++i)
    if (!(radius_m[i] > 0.0) || !std::isfinite(radius_m[i]))
      Bad("slots.radius_m", "entry " + std::to_string(i) + " must be > 0, got " + Num(radius_m[i]));
  for (const Eigen::VectorXd* v : {&phase_rate_radps, &radius_rate_mps}) {
    const char* name = v == &phase_rate_radps ? "slots.phase_rate_radps" : "slots.radius_rate_mps";
    if (v->size() != 0 && v->size() != N)
      Bad(name, "must be empty or have N = " + std::to_string(N) + " entries, got " + std::to_string(v->size()));
    if (!v->allFinite()) Bad(name, "not finite");
  }
  if (!active.empty() && static_cast<int>(active.size()) != N)
    Bad("slots.active", "must be empty or have N = " + std::to_string(N) + " entries, got " +
                            std::to_string(active.size()));
  if (!active.empty() && std::none_of(active.begin(), active.end(), [](char a) { return a != 0; }))
    Bad("slots.active", "no vehicle is active");
  if (!(rate > 0.0) || !(rate <= 1.0)) Bad("slots.rate", "must be in (0, 1], got " + Num(rate));
}

Waypoint SlotWaypoint(const CircleConfig& cfg, const CircleSlots& sl, int i, double theta_cmd, double g) {
  const double rate = sl.rate * cfg.omega_radps * (1.0 - g);
  const double c = std::cos(theta_cmd), s = std::sin(theta_cmd);
  const double r = sl.radius_m.size() ? sl.radius_m[i] : cfg.radius_m;
  Waypoint w;
  w.x_m = r * c;
  w.y_m = r * s;
  w.z_m = cfg.height_m;
  w.psi_rad = 0.0;
  if (sl.phase_rate_radps.size() == 0 && sl.radius_rate_mps.size() == 0) {
    w.vx_mps = -r * s * rate;
    w.vy_mps = r * c * rate;
  } else {  // the slot's own motion too
    const double dth = rate + (sl.phase_rate_radps.size() ? sl.phase_rate_radps[i] : 0.0);
    const double dr = sl.radius_rate_mps.size() ? sl.radius_rate_mps[i] : 0.0;
    w.vx_mps = -r * s * dth + c * dr;
    w.vy_mps = r * c * dth + s * dr;
  }
  return w;
}

CircleOutput Step(const CircleConfig& cfg, CircleState& state, const std::vector<Eigen::Vector3d>& positions_W,
                  double t_s, double dt_s, const CircleSlots* slots) {
  const int N = cfg.N;
  if (static_cast<int>(positions_W.size()) != N)
    throw std::invalid_argument("Step: positions_W has " + std::to_string(positions_W.size()) +
                                " entries, N = " + std::to_string(N));
  static const CircleSlots kAsWritten;
  const CircleSlots& sl = slots ? *slots : kAsWritten;
  if (slots) sl.validate(N);
  const bool custom_phase = sl.phase_rad.size() != 0;
  const bool all_active = sl.active.empty() || std::all_of(sl.active.begin(), sl.active.end(),
                                                           [](char a) { return a != 0; });
  auto on = [&](int i) { return sl.active.empty() || sl.active[i] != 0; };

  CircleOutput out;
  if (!cfg.adaptive) state.eta = t_s - state.lag_s;  // baseline: eta = t (less any slowing)
  out.eta = state.eta;

  out.theta.resize(N);
  Eigen::VectorXd theta_des(N);
  for (int i = 0; i < N; ++i) {
    out.theta[i] = Phase(positions_W[i]);
    theta_des[i] = cfg.omega_radps * state.eta + (custom_phase ? sl.phase_rad[i] : kTwoPi * i / N);  // (6.9)
  }
  if (!custom_phase && all_active) {
    out.e_form = PhaseFormationErrors(out.theta);  // (6.10)
  } else {
    // (6.10) over the ring of active vehicles, each pair against its slots'
    // own phase difference (2 pi / N for the equal slots).
    out.e_form = Eigen::VectorXd::Zero(N);
    std::vector<int> ring;
    for (int i = 0; i < N; ++i)
      if (on(i)) ring.push_back(i);
    if (ring.size() >= 2)
      for (size_t k = 0; k < ring.size(); ++k) {
        const int i = ring[k], j = ring[(k + 1) % ring.size()];
        out.e_form[i] = Wrap(out.theta[i] - out.theta[j] - (theta_des[i] - theta_des[j]));
      }
  }

  // The rows the bias and the cost read: the active vehicles.
  auto active_rows = [&](const Eigen::VectorXd& v) {
    if (all_active) return v;
    Eigen::VectorXd r(N);
    Eigen::Index n = 0;
    for (int i = 0; i < N; ++i)
      if (on(i)) r[n++] = v[i];
    return Eigen::VectorXd(r.head(n));
  };

  // Bias (6.13)-(6.14).
  if (cfg.adaptive) {
    if (cfg.bias_source == BiasSource::kSlotOffsets) {
      Eigen::VectorXd d(N);
      for (int i = 0; i < N; ++i) d[i] = Wrap(out.theta[i] - theta_des[i]);
      out.theta_bias_raw = PhaseBias(active_rows(d), state.theta_bias);
    } else if (cfg.bias_source == BiasSource::kRelativeOffsets) {
      // (6.4) over the phase offsets from the unbiased slots, less the
      // formation's common offset (their median): the min-max centre of
      // wrap(d_i - median d), the common lag behind the moving slots removed.
      Eigen::VectorXd d(N);
      for (int i = 0; i < N; ++i) d[i] = Wrap(out.theta[i] - theta_des[i]);
      d = active_rows(d);
      const double m = MedianColumn(d.transpose())[0];
      for (Eigen::Index i = 0; i < d.size(); ++i) d[i] = Wrap(d[i] - m);
      out.theta_bias_raw = 0.5 * (d.minCoeff() + d.maxCoeff());
    } else {
      const Eigen::VectorXd e = active_rows(out.e_form);
      out.theta_bias_raw = 0.5 * (e.minCoeff() + e.maxCoeff());
    }
    out.theta_bias = std::clamp(out.theta_bias_raw, -cfg.theta_max_rad, cfg.theta_max_rad);
  }
  state.theta_bias = out.theta_bias;

  // Commands (6.12), tracking errors (6.11), velocity shaping (6.15).
  out.theta_cmd.resize(N);
  out.e_track.resize(N);
  for (int i = 0; i < N; ++i) {
    out.theta_cmd[i] = Wrap(out.theta_bias + theta_des[i]);
    out.e_track[i] = Wrap(out.theta[i] - out.theta_cmd[i]);
  }
  if (all_active) {
    out.cost = TrackingCost(out.e_track.transpose(), cfg.Q);
  } else {
    Eigen::VectorXd q = cfg.Q.size() ? cfg.Q : Eigen::VectorXd::Ones(N);
    out.cost = TrackingCost(active_rows(out.e_track).transpose(), active_rows(q));
  }
  out.g = cfg.adaptive ? Sigmoid(out.cost, cfg.alpha, cfg.beta) : 0.0;

  // Waypoints (6.8) with the slot's feed-forward velocity.
  out.waypoints.resize(N);
  for (int i = 0; i < N; ++i) out.waypoints[i] = SlotWaypoint(cfg, sl, i, out.theta_cmd[i], out.g);

  state.eta += sl.rate * (1.0 - out.g) * dt_s;  // (6.12)
  if (!cfg.adaptive) state.lag_s += (1.0 - sl.rate) * dt_s;
  return out;
}

}  // namespace raven::formation
