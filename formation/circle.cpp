#include "formation/circle.h"
#include "formation/internal/circle_law.h"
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

namespace internal {

Eigen::VectorXd ThetaDes(const CircleConfig& cfg, const CircleSlots& sl, double eta) {
  const int N = cfg.N;
  const bool custom_phase = sl.phase_rad.size() != 0;
  Eigen::VectorXd theta_des(N);
  for (int i = 0; i < N; ++i)
    theta_des[i] = cfg.omega_radps * eta + (custom_phase ? sl.phase_rad[i] : kTwoPi * i / N);  // (6.9)
  return theta_des;
}

static bool AllOf(const std::vector<char>& known) {
  return std::all_of(known.begin(), known.end(), [](char k) { return k != 0; });
}

// (6.10) over the ring of the known vehicles, as Step over the active ones.
Eigen::VectorXd RingFormErrors(const Eigen::VectorXd& theta, const Eigen::VectorXd& theta_des,
                               const std::vector<char>& known, bool custom_phase) {
  const int N = static_cast<int>(theta.size());
  if (!custom_phase && AllOf(known)) return PhaseFormationErrors(theta);
  Eigen::VectorXd e = Eigen::VectorXd::Zero(N);
  std::vector<int> ring;
  for (int i = 0; i < N; ++i)
    if (known[i]) ring.push_back(i);
  if (ring.size() >= 2)
    for (size_t k = 0; k < ring.size(); ++k) {
      const int i = ring[k], j = ring[(k + 1) % ring.size()];
      e[i] = Wrap(theta[i] - theta[j] - (theta_des[i] - theta_des[j]));
    }
  return e;
}

CircleView EvaluateCircle(const CircleConfig& cfg, const CircleSlots& sl, const Eigen::VectorXd& theta,
                          const std::vector<char>& known, double eta, double chart, double dt_s) {
  const int N = cfg.N;
  const bool all_known = AllOf(known);
  const bool any_known = std::any_of(known.begin(), known.end(), [](char k) { return k != 0; });
  CircleView v;
  v.theta_des = ThetaDes(cfg, sl, eta);
  v.e_form = RingFormErrors(theta, v.theta_des, known, sl.phase_rad.size() != 0);

  auto rows = [&](const Eigen::VectorXd& x) {
    if (all_known) return x;
    Eigen::VectorXd r(N);
    Eigen::Index n = 0;
    for (int i = 0; i < N; ++i)
      if (known[i]) r[n++] = x[i];
    return Eigen::VectorXd(r.head(n));
  };

  // Bias (6.13)-(6.14); with nobody known, the last one.
  if (cfg.adaptive && !any_known) {
    v.bias_raw = v.bias = chart;
  } else if (cfg.adaptive) {
    if (cfg.bias_source == BiasSource::kSlotOffsets) {
      Eigen::VectorXd d(N);
      for (int i = 0; i < N; ++i) d[i] = Wrap(theta[i] - v.theta_des[i]);
      v.bias_raw = PhaseBias(rows(d), chart);
    } else if (cfg.bias_source == BiasSource::kRelativeOffsets) {
      Eigen::VectorXd d(N);
      for (int i = 0; i < N; ++i) d[i] = Wrap(theta[i] - v.theta_des[i]);
      d = rows(d);
      const double m = MedianColumn(d.transpose())[0];
      for (Eigen::Index i = 0; i < d.size(); ++i) d[i] = Wrap(d[i] - m);
      v.bias_raw = 0.5 * (d.minCoeff() + d.maxCoeff());
    } else {
      const Eigen::VectorXd e = rows(v.e_form);
      v.bias_raw = 0.5 * (e.minCoeff() + e.maxCoeff());
    }
    v.bias = std::clamp(v.bias_raw, -cfg.theta_max_rad, cfg.theta_max_rad);
    // The slew bound, from the previous bias (the chart) by the shorter way.
    const double step = Wrap(v.bias - chart), max_step = cfg.bias_rate_radps * dt_s;
    if (std::abs(step) > max_step) v.bias = Wrap(chart + std::copysign(max_step, step));
  }

  // The vehicle the others yield to keeps its unbiased slot (bias_self
  // false): the one furthest from the median offset, if any vehicle is off
  // it at all (with every offset the same nobody is yielded to). It moves
  // by the offset all share where the bias counts that (kSlotOffsets: the
  // median), so that a common lag moves every command alike.
  if (cfg.adaptive && any_known && !cfg.bias_self) {
    Eigen::VectorXd d(N);
    for (int i = 0; i < N; ++i) d[i] = Wrap(theta[i] - v.theta_des[i]);
    const double m = MedianColumn(rows(d).transpose())[0];
    double worst = 0.0;
    for (int i = 0; i < N; ++i)
      if (known[i] && std::abs(Wrap(d[i] - m)) > worst) {
        worst = std::abs(Wrap(d[i] - m));
        v.unbiased = i;
      }
    if (cfg.bias_source == BiasSource::kSlotOffsets)
      v.unbiased_shift = std::clamp(m, -cfg.theta_max_rad, cfg.theta_max_rad);
  }
  // Commands (6.12), tracking errors (6.11), velocity shaping (6.15).
  v.theta_cmd.resize(N);
  v.e_track.resize(N);
  for (int i = 0; i < N; ++i) {
    v.theta_cmd[i] = Wrap((i == v.unbiased ? v.unbiased_shift : v.bias) + v.theta_des[i]);
    v.e_track[i] = Wrap(theta[i] - v.theta_cmd[i]);
  }
  if (all_known) {
    v.cost = TrackingCost(v.e_track.transpose(), cfg.Q);
  } else {
    Eigen::VectorXd q = cfg.Q.size() ? cfg.Q : Eigen::VectorXd::Ones(N);
    v.cost = TrackingCost(rows(v.e_track).transpose(), rows(q));
  }
  v.g = cfg.adaptive ? Sigmoid(v.cost, cfg.alpha, cfg.beta) : 0.0;
  return v;
}

}  // namespace internal

void CircleConfig::validate() const {
  if (N < 2) Bad("N", "need at least 2 vehicles, got " + std::to_string(N));
  if (!(radius_m > 0.0) || !std::isfinite(radius_m)) Bad("radius_m", "must be > 0, got " + Num(radius_m));
  if (!std::isfinite(height_m)) Bad("height_m", "must be finite, got " + Num(height_m));
  if (!std::isfinite(omega_radps)) Bad("omega_radps", "must be finite, got " + Num(omega_radps));
  if (!(alpha > 0.0) || !std::isfinite(alpha)) Bad("alpha", "must be > 0, got " + Num(alpha));
  if (!(beta >= 0.0) || !std::isfinite(beta)) Bad("beta", "must be >= 0, got " + Num(beta));
  if (!(bias_rate_radps > 0.0)) Bad("bias_rate_radps", "must be > 0, got " + Num(bias_rate_radps));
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
    Bad("slots.phase_rad",
        "must be empty or have N = " + std::to_string(N) + " entries, got " + std::to_string(phase_rad.size()));
  for (Eigen::Index i = 0; i < phase_rad.size(); ++i)
    if (!std::isfinite(phase_rad[i])) Bad("slots.phase_rad", "entry " + std::to_string(i) + " is not finite");
  if (radius_m.size() != 0 && radius_m.size() != N)
    Bad("slots.radius_m",
        "must be empty or have N = " + std::to_string(N) + " entries, got " + std::to_string(radius_m.size()));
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
    Bad("slots.active",
        "must be empty or have N = " + std::to_string(N) + " entries, got " + std::to_string(active.size()));
  if (!active.empty() && std::none_of(active.begin(), active.end(), [](char a) { return a != 0; }))
    Bad("slots.active", "no vehicle is active");
  if (!(rate >= 0.0) || !(rate <= 1.0)) Bad("slots.rate", "must be in [0, 1], got " + Num(rate));
}

Waypoint SlotWaypoint(const CircleConfig& cfg, const CircleSlots& sl, int i, double theta_cmd, double g,
                      double bias_rate) {
  const double rate = sl.rate * cfg.omega_radps * (1.0 - g) + bias_rate;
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
    w.ax_mps2 = -r * c * rate * rate;
    w.ay_mps2 = -r * s * rate * rate;
  } else {  // the slot's own motion too
    const double dth = rate + (sl.phase_rate_radps.size() ? sl.phase_rate_radps[i] : 0.0);
    const double dr = sl.radius_rate_mps.size() ? sl.radius_rate_mps[i] : 0.0;
    w.vx_mps = -r * s * dth + c * dr;
    w.vy_mps = r * c * dth + s * dr;
    w.ax_mps2 = -r * c * dth * dth;
    w.ay_mps2 = -r * s * dth * dth;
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
  CircleOutput out;
  if (!cfg.adaptive) state.eta = t_s - state.lag_s;  // baseline: eta = t (less any slowing)
  out.eta = state.eta;

  out.theta.resize(N);
  for (int i = 0; i < N; ++i) out.theta[i] = Phase(positions_W[i]);
  // (6.9)-(6.15) over the active vehicles: the one evaluation StepLimited
  // (formation/communication.cpp) runs per vehicle over what it has heard.
  std::vector<char> active(static_cast<size_t>(N));
  for (int i = 0; i < N; ++i) active[i] = sl.active.empty() || sl.active[i] != 0;
  const double bias_before = state.theta_bias;
  const internal::CircleView v =
      internal::EvaluateCircle(cfg, sl, out.theta, active, state.eta, state.theta_bias, dt_s);
  out.e_form = v.e_form;
  out.theta_bias_raw = v.bias_raw;
  out.theta_bias = v.bias;
  state.theta_bias = out.theta_bias;
  out.theta_cmd = v.theta_cmd;
  out.e_track = v.e_track;
  out.cost = v.cost;
  out.g = v.g;

  // Waypoints (6.8) with the slot's feed-forward velocity.
  out.waypoints.resize(N);
  const double bias_rate = cfg.bias_velocity && dt_s > 0 ? Wrap(out.theta_bias - bias_before) / dt_s : 0.0;
  for (int i = 0; i < N; ++i)
    out.waypoints[i] = SlotWaypoint(cfg, sl, i, out.theta_cmd[i], out.g, i == v.unbiased ? 0.0 : bias_rate);

  state.eta += sl.rate * (1.0 - out.g) * dt_s;  // (6.12)
  if (!cfg.adaptive) state.lag_s += (1.0 - sl.rate) * dt_s;
  return out;
}

}  // namespace raven::formation
