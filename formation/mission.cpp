#include "formation/mission.h"
#include "formation/internal/bad_field.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace raven::formation {

namespace {

using internal::Bad;
using internal::Num;

constexpr double kTwoPi = 2.0 * M_PI;
constexpr double kSlack = 1e-9;  // [s] sample times are sums of steps (as health.cpp)

Eigen::VectorXd EqualPhases(int N) {
  Eigen::VectorXd p(N);
  for (int i = 0; i < N; ++i) p[i] = kTwoPi * i / N;  // (6.9)
  return p;
}

// The slots now: where the transition from `from` to `to` begun at t0 is.
// And how fast they move (phase_rate [rad/s], radius_rate [m/s]).
void SlotsNow(const MissionConfig& cfg, const MissionState& s, double t_s, Eigen::VectorXd& phase,
              Eigen::VectorXd& radius, Eigen::VectorXd* phase_rate = nullptr, Eigen::VectorXd* radius_rate = nullptr) {
  if (phase_rate) *phase_rate = Eigen::VectorXd::Zero(s.N);
  if (radius_rate) *radius_rate = Eigen::VectorXd::Zero(s.N);
  if (std::isnan(s.respace_t0_s)) {
    phase = s.phase_to;
    radius = s.radius_to;
    return;
  }
  const double x = std::clamp((t_s - s.respace_t0_s) / cfg.respace_s, 0.0, 1.0);
  const double w = x * x * (3.0 - 2.0 * x);               // smoothstep: no step in the command's rate
  const double dw = 6.0 * x * (1.0 - x) / cfg.respace_s;  // its rate [1/s]
  phase.resize(s.N);
  for (int i = 0; i < s.N; ++i) {
    const double move = Wrap(s.phase_to[i] - s.phase_from[i]);
    phase[i] = s.phase_from[i] + w * move;
    if (phase_rate) (*phase_rate)[i] = dw * move;
  }
  radius = s.radius_from + w * (s.radius_to - s.radius_from);
  if (radius_rate) *radius_rate = dw * (s.radius_to - s.radius_from);
}

// A smoothstep change over `ramp` [s] begun tau [s] ago: its fraction
// S = 3 x^2 - 2 x^3, x = tau / ramp clamped to [0, 1] (ramp 0: a step).
double Smoothstep(double tau, double ramp) {
  if (ramp <= 0.0) return tau >= 0.0 ? 1.0 : 0.0;
  if (tau <= 0.0) return 0.0;
  if (tau >= ramp) return 1.0;
  const double x = tau / ramp;
  return x * x * (3.0 - 2.0 * x);
}

// The integral of Smoothstep over [0, tau] [s]: ramp (x^3 - x^4 / 2), then
// tau - ramp / 2 (ramp 0: tau).
double SmoothstepIntegral(double tau, double ramp) {
  if (tau <= 0.0) return 0.0;
  if (ramp <= 0.0) return tau;
  if (tau >= ramp) return tau - 0.5 * ramp;
  const double x = tau / ramp;
  return ramp * x * x * x * (1.0 - 0.5 * x);
}

// The formation's speed now: the smoothstep from rate_from to rate_to.
double RateNow(const MissionConfig& cfg, const MissionState& s, double t_s) {
  if (std::isnan(s.rate_t0_s)) return s.rate_to;
  const double S = Smoothstep(t_s - s.rate_t0_s, cfg.ramp_s);
  return S >= 1.0 ? s.rate_to : s.rate_from + (s.rate_to - s.rate_from) * S;
}

// A retired vehicle's stop and descent, tau after it began: the horizontal
// velocity v0 ramps down to rest over ramp_s (so the command comes to rest
// v0 ramp_s / 2 beyond `from`), and the height goes down to the landing's
// at `speed`, rest to rest, the speed rising and falling by smoothsteps
// over ramp_s (shorter for a drop shorter than speed ramp_s).
Waypoint Descent(const MissionConfig& cfg, const Retirement& r, double t_s) {
  Waypoint w;
  const double tau = t_s - r.descent_t0_s;
  const double T = cfg.ramp_s, speed = cfg.land_speed_mps;
  const Eigen::Vector2d stop = r.v0 * (tau - SmoothstepIntegral(tau, T));
  const double slowing = 1.0 - Smoothstep(tau, T);
  w.x_m = r.from.x() + stop.x();
  w.y_m = r.from.y() + stop.y();
  w.vx_mps = r.v0.x() * slowing;
  w.vy_mps = r.v0.y() * slowing;
  const double drop = r.from.z() - r.landing.z();
  const double Td = drop > 0.0 ? std::min(T, drop / speed) : 0.0;
  const double total = drop > 0.0 ? drop / speed + Td : 0.0;
  w.z_m = tau < total ? r.from.z() - speed * (SmoothstepIntegral(tau, Td) - SmoothstepIntegral(tau - (total - Td), Td))
                      : r.landing.z();
  w.psi_rad = 0.0;
  return w;
}

}  // namespace

std::optional<MissionPolicy> ParseMissionPolicy(const std::string& n) {
  if (n == "none") return MissionPolicy::kNone;
  if (n == "widen") return MissionPolicy::kWiden;
  if (n == "retire") return MissionPolicy::kRetire;
  if (n == "slow") return MissionPolicy::kSlow;
  return std::nullopt;
}

const char* MissionPolicyName(MissionPolicy p) {
  switch (p) {
    case MissionPolicy::kWiden:
      return "widen";
    case MissionPolicy::kRetire:
      return "retire";
    case MissionPolicy::kSlow:
      return "slow";
    default:
      return "none";
  }
}

void MissionConfig::validate() const {
  if (!(widen_gap > 1.0) || !std::isfinite(widen_gap)) Bad("widen_gap", "must be > 1, got " + Num(widen_gap));
  if (!(widen_radius_m >= 0.0) || !std::isfinite(widen_radius_m))
    Bad("widen_radius_m", "must be >= 0, got " + Num(widen_radius_m));
  if (!(respace_s > 0.0) || !std::isfinite(respace_s)) Bad("respace_s", "must be > 0, got " + Num(respace_s));
  if (!(slow_rate > 0.0) || !(slow_rate < 1.0)) Bad("slow_rate", "must be in (0, 1), got " + Num(slow_rate));
  if (!(track_ok_m > 0.0) || !std::isfinite(track_ok_m)) Bad("track_ok_m", "must be > 0, got " + Num(track_ok_m));
  if (!(resume_dwell_s >= 0.0) || !std::isfinite(resume_dwell_s))
    Bad("resume_dwell_s", "must be >= 0, got " + Num(resume_dwell_s));
  if (!(land_offset_m > 0.0) || !std::isfinite(land_offset_m))
    Bad("land_offset_m", "must be > 0, got " + Num(land_offset_m));
  if (!(land_speed_mps > 0.0) || !std::isfinite(land_speed_mps))
    Bad("land_speed_mps", "must be > 0, got " + Num(land_speed_mps));
  if (!std::isfinite(land_height_m)) Bad("land_height_m", "must be finite, got " + Num(land_height_m));
  if (!(ramp_s >= 0.0) || !std::isfinite(ramp_s)) Bad("ramp_s", "must be >= 0, got " + Num(ramp_s));
}

MissionState MakeMissionState(const MissionConfig& cfg, const CircleConfig& circle) {
  cfg.validate();
  circle.validate();
  MissionState s;
  s.N = circle.N;
  s.degraded.assign(s.N, 0);
  s.retired.assign(s.N, 0);
  s.way_out.resize(s.N);
  s.phase_from = s.phase_to = EqualPhases(s.N);
  s.radius_from = s.radius_to = Eigen::VectorXd::Constant(s.N, circle.radius_m);
  s.waiting_for.assign(s.N, 0);
  s.tracking_since_s.assign(s.N, NAN);
  return s;
}

Eigen::VectorXd TargetPhases(const MissionConfig& cfg, int N, const std::vector<char>& degraded,
                             const std::vector<char>& retired, const Eigen::VectorXd& current) {
  std::vector<int> active;
  for (int i = 0; i < N; ++i)
    if (!retired[i]) active.push_back(i);
  const bool any_retired = static_cast<int>(active.size()) < N;
  int anchor = -1;
  for (int i : active)
    if (degraded[i]) {
      anchor = i;
      break;
    }
  if (!any_retired && anchor < 0) return EqualPhases(N);
  Eigen::VectorXd p = current;
  if (any_retired) {
    // N_active equal slots in ring order, shifted by the min-max of the moves.
    const int M = static_cast<int>(active.size());
    Eigen::VectorXd d(M);
    for (int k = 0; k < M; ++k) d[k] = Wrap(current[active[k]] - kTwoPi * k / M);
    const double c = PhaseBias(d, d[0]);
    for (int k = 0; k < M; ++k) p[active[k]] = c + kTwoPi * k / M;
    return p;
  }
  // widen: gap k joins vehicle k to k + 1; wider next to a degraded vehicle.
  Eigen::VectorXd gap(N);
  for (int k = 0; k < N; ++k) gap[k] = degraded[k] || degraded[(k + 1) % N] ? cfg.widen_gap : 1.0;
  const double total = gap.sum();
  double acc = 0.0;
  for (int m = 0; m < N; ++m) {
    const int i = (anchor + m) % N;
    p[i] = current[anchor] + kTwoPi * acc / total;
    acc += gap[i];
  }
  return p;
}

namespace {

// Acts on each vehicle whose health decision changed since the last step,
// as the policy says, and logs what it did in out.actions. True if the slots
// are to be re-spaced.
bool ActOnDecisions(const MissionConfig& cfg, MissionState& s, double t_s, const std::vector<char>& degraded,
                    MissionOutput& out) {
  const int N = s.N;
  bool respace = false;
  char buf[200];
  for (int i = 0; i < N; ++i) {
    if ((degraded[i] != 0) == (s.degraded[i] != 0)) continue;
    s.degraded[i] = degraded[i] ? 1 : 0;
    if (s.retired[i]) continue;  // a retired vehicle does not come back
    switch (cfg.policy) {
      case MissionPolicy::kWiden:
        respace = true;
        if (degraded[i])
          std::snprintf(buf, sizeof buf, "widen: the gaps beside it to %gx, its slot %g m out; re-spacing over %g s",
                        cfg.widen_gap, cfg.widen_radius_m, cfg.respace_s);
        else
          std::snprintf(buf, sizeof buf, "equal: healthy again; back to equal slots over %g s", cfg.respace_s);
        out.actions.push_back({t_s, i, degraded[i] ? "widen" : "equal", buf});
        break;
      case MissionPolicy::kRetire: {
        if (!degraded[i]) break;
        const int left = static_cast<int>(std::count(s.retired.begin(), s.retired.end(), 0)) - 1;
        if (left < 1) {
          out.actions.push_back({t_s, i, "keep", "keep: the last vehicle of the formation stays in it"});
          break;
        }
        s.retired[i] = 1;
        s.way_out[i] = Retirement{};
        s.way_out[i].t0_s = t_s;
        respace = true;
        std::snprintf(buf, sizeof buf,
                      "retire: out of the formation, in its gap to %g m outside the circle, then down to %g m; "
                      "the others re-space to %d over %g s",
                      cfg.land_offset_m, cfg.land_height_m, left, cfg.respace_s);
        out.actions.push_back({t_s, i, "retire", buf});
        break;
      }
      case MissionPolicy::kSlow:
        s.waiting_for[i] = degraded[i] ? 1 : 0;
        s.tracking_since_s[i] = NAN;
        if (degraded[i] && !s.slowing) {
          s.slowing = true;
          std::snprintf(buf, sizeof buf,
                        "slow: the formation at %gx until this vehicle is within %g m of its command for %g s",
                        cfg.slow_rate, cfg.track_ok_m, cfg.resume_dwell_s);
          out.actions.push_back({t_s, i, "slow", buf});
        }
        break;
      default:
        break;
    }
  }
  return respace;
}

// While slowed: a degraded vehicle stops being waited for once it has
// tracked its command within track_ok_m for resume_dwell_s; with none left
// waited for, the formation resumes full speed.
void ResumeWhenTracking(const MissionConfig& cfg, MissionState& s, double t_s, const Eigen::VectorXd& track_error_m,
                        MissionOutput& out) {
  const int N = s.N;
  bool waiting = false;
  for (int i = 0; i < N; ++i) {
    if (!s.waiting_for[i]) continue;
    if (track_error_m[i] < cfg.track_ok_m) {
      if (std::isnan(s.tracking_since_s[i])) s.tracking_since_s[i] = t_s;
      if (t_s - s.tracking_since_s[i] >= cfg.resume_dwell_s - kSlack) s.waiting_for[i] = 0;
    } else {
      s.tracking_since_s[i] = NAN;
    }
    waiting = waiting || s.waiting_for[i];
  }
  if (!waiting) {
    s.slowing = false;
    out.actions.push_back({t_s, -1, "resume", "resume: every degraded vehicle tracks again; full speed"});
  }
}

// Retired vehicles: out of the ring's active slots; each flies out in its
// gap until it would come to rest land_offset_m beyond the circle, then
// stops and goes down to land_height_m.
void FlyRetirements(const MissionConfig& cfg, const CircleConfig& circle, MissionState& s, double t_s,
                    const std::vector<Eigen::Vector3d>& commanded,
                    const std::vector<Eigen::Vector2d>& commanded_velocity, const Eigen::VectorXd& radius,
                    const Eigen::VectorXd& radius_rate, MissionOutput& out) {
  const int N = s.N;
  char buf[200];
  out.slots.active.resize(N);
  if (out.slots.radius_m.size() == 0) out.slots.radius_m = radius;
  if (out.slots.radius_rate_mps.size() == 0) out.slots.radius_rate_mps = radius_rate;
  for (int i = 0; i < N; ++i) {
    out.slots.active[i] = s.retired[i] ? 0 : 1;
    if (!s.retired[i]) continue;
    Retirement& r = s.way_out[i];
    // Its way out: land_speed outward, reached by a smoothstep over ramp_s.
    const double out_m = cfg.land_speed_mps * SmoothstepIntegral(t_s - r.t0_s, cfg.ramp_s);
    // Where its command would come to rest if it stopped now (the stop
    // carries it v ramp_s / 2 on): it stops once that is land_offset
    // outside the circle (with steps, once it is there itself).
    const Eigen::Vector2d v_now = commanded_velocity.empty() ? Eigen::Vector2d::Zero() : commanded_velocity[i];
    const Eigen::Vector2d rest = commanded[i].head<2>() + 0.5 * cfg.ramp_s * v_now;
    const bool far_enough = cfg.ramp_s > 0.0 ? rest.norm() >= circle.radius_m + cfg.land_offset_m - 1e-12
                                             : out_m >= cfg.land_offset_m - 1e-12;
    if (!r.descending && far_enough) {
      // Out beyond the circle: the command ramps to rest and goes down.
      r.descending = true;
      r.descent_t0_s = t_s;
      r.from = commanded[i];
      r.v0 = v_now;
      r.landing = Eigen::Vector3d(rest.x(), rest.y(), cfg.land_height_m);
      std::snprintf(buf, sizeof buf, "land: going down at (%.2f, %.2f) m, %.2f m from the centre", r.landing.x(),
                    r.landing.y(), std::hypot(r.landing.x(), r.landing.y()));
      out.actions.push_back({t_s, i, "land", buf});
    }
    if (r.descending)
      out.override_wp[i] = Descent(cfg, r, t_s);
    else {  // in its gap, on the way out
      out.slots.radius_m[i] = radius[i] + out_m;
      out.slots.radius_rate_mps[i] += cfg.land_speed_mps * Smoothstep(t_s - r.t0_s, cfg.ramp_s);
    }
  }
}

}  // namespace

MissionOutput UpdateMission(const MissionConfig& cfg, const CircleConfig& circle, MissionState& s, double t_s,
                            const std::vector<char>& degraded, const Eigen::VectorXd& track_error_m,
                            const std::vector<Eigen::Vector3d>& commanded,
                            const std::vector<Eigen::Vector2d>& commanded_velocity) {
  const int N = s.N;
  if (static_cast<int>(degraded.size()) != N || track_error_m.size() != N || static_cast<int>(commanded.size()) != N ||
      (!commanded_velocity.empty() && static_cast<int>(commanded_velocity.size()) != N))
    throw std::invalid_argument("UpdateMission: inputs must have N = " + std::to_string(N) + " entries");
  MissionOutput out;
  out.override_wp.assign(N, std::nullopt);
  if (cfg.policy == MissionPolicy::kNone) return out;

  Eigen::VectorXd phase, radius, phase_rate, radius_rate;
  SlotsNow(cfg, s, t_s, phase, radius);
  const bool respace = ActOnDecisions(cfg, s, t_s, degraded, out);
  if (respace) {
    s.phase_from = phase;
    s.radius_from = radius;
    s.phase_to = TargetPhases(cfg, N, s.degraded, s.retired, phase);
    s.radius_to = Eigen::VectorXd::Constant(N, circle.radius_m);
    if (cfg.policy == MissionPolicy::kWiden)
      for (int i = 0; i < N; ++i)
        if (s.degraded[i]) s.radius_to[i] += cfg.widen_radius_m;
    s.respace_t0_s = t_s;
  }
  SlotsNow(cfg, s, t_s, phase, radius, &phase_rate, &radius_rate);

  if (cfg.policy == MissionPolicy::kSlow && s.slowing) ResumeWhenTracking(cfg, s, t_s, track_error_m, out);
  const double target_rate = s.slowing ? cfg.slow_rate : 1.0;
  if (target_rate != s.rate_to) {
    s.rate_from = RateNow(cfg, s, t_s);
    s.rate_to = target_rate;
    s.rate_t0_s = t_s;
  }
  out.slots.rate = RateNow(cfg, s, t_s);

  // The slots: only once the manager has moved one, so that a mission with a
  // policy but no decision flies the law as written, bit for bit.
  if (!std::isnan(s.respace_t0_s)) {
    out.slots.phase_rad = phase;
    out.slots.radius_m = radius;
    out.slots.phase_rate_radps = phase_rate;
    out.slots.radius_rate_mps = radius_rate;
  }
  if (std::any_of(s.retired.begin(), s.retired.end(), [](char r) { return r != 0; }))
    FlyRetirements(cfg, circle, s, t_s, commanded, commanded_velocity, radius, radius_rate, out);
  return out;
}

}  // namespace raven::formation
