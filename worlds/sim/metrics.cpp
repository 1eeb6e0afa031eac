#include "worlds/sim/metrics.h"

#include "worlds/sim/watchdog.h"

#include <cmath>
#include <complex>
#include <cstdio>
#include <initializer_list>

namespace raven::worlds {
namespace {

double Deg(double rad) { return rad * 180.0 / M_PI; }

// sqrt(integral |p - cmd|^2 dt) over [t0, t1).
double ErrorNorm(const std::vector<TraceSample>& tr, double t0, double t1) {
  double sum = 0;
  bool any = false;
  for (size_t k = 1; k < tr.size(); ++k) {
    if (tr[k].t < t0 || tr[k].t >= t1) continue;
    const double dt = tr[k].t - tr[k - 1].t;
    sum += (tr[k].p - tr[k].cmd.head<3>()).squaredNorm() * dt;
    any = true;
  }
  return any ? std::sqrt(sum) : NAN;
}

}  // namespace

namespace {

// The figures after the failure at tf: error norms by window, largest
// attitude, departure and altitude drop, and the time to return within
// return_radius_m.
void AfterFailure(const std::vector<TraceSample>& tr, const MetricsOptions& o, double t_end, FlightMetrics& m) {
  const double tf = m.failure_time_s;
  m.error_before = ErrorNorm(tr, 0, tf);
  m.error_transient = ErrorNorm(tr, tf, tf + o.transient_s);
  m.error_after = ErrorNorm(tr, tf + o.transient_s, t_end);
  m.max_roll_after_deg = m.max_pitch_after_deg = m.departure_radius_m = m.altitude_drop_m = 0;
  double last_outside = tf;
  for (const auto& s : tr) {
    if (s.t < tf) continue;
    m.max_roll_after_deg = std::max(m.max_roll_after_deg, std::abs(Deg(s.rpy.x())));
    m.max_pitch_after_deg = std::max(m.max_pitch_after_deg, std::abs(Deg(s.rpy.y())));
    m.departure_radius_m = std::max(m.departure_radius_m, (s.p.head<2>() - s.cmd.head<2>()).norm());
    m.altitude_drop_m = std::max(m.altitude_drop_m, s.cmd.z() - s.p.z());
    if ((s.p - s.cmd.head<3>()).norm() > o.return_radius_m) last_outside = s.t;
  }
  const bool settled = (tr.back().p - tr.back().cmd.head<3>()).norm() <= o.return_radius_m;
  m.return_time_s = settled ? last_outside - tf : NAN;
}

// Control power at spectrum_hz after the failure: a DFT bin of each
// de-meaned input over the transient window (fig. 5-5).
void ControlPower(const std::vector<TraceSample>& tr, const MetricsOptions& o, FlightMetrics& m) {
  const double tf = m.failure_time_s;
  std::vector<const TraceSample*> w;
  for (const auto& s : tr)
    if (s.t >= tf && s.t < tf + o.transient_s) w.push_back(&s);
  if (w.size() <= 8) return;
  const double dt = w[1]->t - w[0]->t;
  m.power_10hz = 0;
  for (int j = 0; j < 4; ++j) {
    double mean = 0;
    for (auto* s : w) mean += s->U[j];
    mean /= static_cast<double>(w.size());
    std::complex<double> X = 0;
    for (size_t k = 0; k < w.size(); ++k)
      X += (w[k]->U[j] - mean) * std::polar(1.0, -2.0 * M_PI * o.spectrum_hz * k * dt);
    m.power_10hz += std::norm(X) / static_cast<double>(w.size());
  }
}

// Steps of the altitude command: 10-90% rise time and overshoot, until
// the next step (or the end), averaged over the up and the down steps.
void StepResponses(const std::vector<TraceSample>& tr, FlightMetrics& m) {
  double up_rise = 0, down_rise = 0, up_os = 0, down_os = 0;
  int n_up = 0, n_down = 0, n_up_os = 0, n_down_os = 0;
  for (size_t k = 1; k < tr.size(); ++k) {
    const double z0 = tr[k - 1].cmd.z(), z1 = tr[k].cmd.z();
    if (std::abs(z1 - z0) < 1e-6) continue;
    const double step = z1 - z0;
    const double start = tr[k - 1].p.z();
    double t10 = NAN, t90 = NAN, peak = 0;
    for (size_t j = k; j < tr.size() && std::abs(tr[j].cmd.z() - z1) < 1e-9; ++j) {
      const double frac = (tr[j].p.z() - start) / (z1 - start);
      if (std::isnan(t10) && frac >= 0.1) t10 = tr[j].t;
      if (std::isnan(t90) && frac >= 0.9) t90 = tr[j].t;
      peak = std::max(peak, (tr[j].p.z() - z1) / step);
    }
    const bool up = step > 0;
    if (!std::isnan(t90)) {
      (up ? up_rise : down_rise) += t90 - t10;
      ++(up ? n_up : n_down);
    }
    (up ? up_os : down_os) += 100.0 * peak;
    ++(up ? n_up_os : n_down_os);
  }
  if (n_up) m.rise_up_s = up_rise / n_up;
  if (n_down) m.rise_down_s = down_rise / n_down;
  if (n_up_os) m.overshoot_up_pct = up_os / n_up_os;
  if (n_down_os) m.overshoot_down_pct = down_os / n_down_os;
}

// Figures whose window ends after the vehicle went down, or after a fault,
// are a wreck's (or a broken state's): absent, and why.
void DropWreckFigures(const MetricsOptions& o, const FlightEnd& end, FlightMetrics& m) {
  if (std::isnan(m.failure_time_s) || (std::isnan(end.down_s) && std::isnan(end.fault_s))) return;
  const bool fault_first = !std::isnan(end.fault_s) && !(end.down_s <= end.fault_s);
  const double cut = fault_first ? end.fault_s : end.down_s;
  const double tf = m.failure_time_s;
  bool any = false;
  auto drop = [&](double window_end, std::initializer_list<double*> figures) {
    if (!(cut < window_end)) return;
    for (double* f : figures) *f = NAN;
    any = true;
  };
  drop(tf, {&m.error_before});
  drop(tf + o.transient_s, {&m.error_transient, &m.power_10hz});
  drop(INFINITY, {&m.max_roll_after_deg, &m.max_pitch_after_deg, &m.departure_radius_m, &m.return_time_s,
                  &m.altitude_drop_m, &m.error_after});
  if (any) {
    char b[80];
    std::snprintf(b, sizeof b, "%s at %.2f s", fault_first ? "numerical fault" : "vehicle down", cut);
    m.absent_reason = b;
  }
}

}  // namespace

FlightMetrics ComputeMetrics(const std::vector<TraceSample>& tr, const MetricsOptions& o, const FlightEnd& end) {
  FlightMetrics m;
  if (tr.size() < 2) return m;
  const double t_end = tr.back().t + (tr[1].t - tr[0].t);
  for (const auto& s : tr)
    if (std::isnan(m.failure_time_s) && s.lambda.minCoeff() < 1.0) m.failure_time_s = s.t;
  m.error_total = ErrorNorm(tr, 0, t_end);
  for (size_t k = 1; k < tr.size(); ++k)
    if (tr[k].saturated) m.saturated_s += tr[k].t - tr[k - 1].t;
  m.lambda_hat_final = tr.back().lambda_hat;
  m.lambda_true_final = tr.back().lambda.mean();
  if (!std::isnan(m.failure_time_s)) {
    AfterFailure(tr, o, t_end, m);
    ControlPower(tr, o, m);
  }
  StepResponses(tr, m);
  DropWreckFigures(o, end, m);
  return m;
}

nlohmann::json ToJson(const FlightMetrics& m) {
  auto v = [](double x) { return FigureJson(x); };  // the JSON policy of worlds/sim/watchdog.h
  return {{"failure_time_s", v(m.failure_time_s)},
          {"max_roll_after_failure_deg", v(m.max_roll_after_deg)},
          {"max_pitch_after_failure_deg", v(m.max_pitch_after_deg)},
          {"departure_radius_m", v(m.departure_radius_m)},
          {"return_within_15cm_s", v(m.return_time_s)},
          {"altitude_drop_m", v(m.altitude_drop_m)},
          {"error_norm_before", v(m.error_before)},
          {"error_norm_transient", v(m.error_transient)},
          {"error_norm_after", v(m.error_after)},
          {"error_norm_total", v(m.error_total)},
          {"rise_time_up_s", v(m.rise_up_s)},
          {"rise_time_down_s", v(m.rise_down_s)},
          {"overshoot_up_pct", v(m.overshoot_up_pct)},
          {"overshoot_down_pct", v(m.overshoot_down_pct)},
          {"time_at_actuator_limits_s", v(m.saturated_s)},
          {"control_power_10hz", v(m.power_10hz)},
          {"lambda_hat_final", v(m.lambda_hat_final)},
          {"lambda_true_final", v(m.lambda_true_final)},
          {"absent_reason", m.absent_reason.empty() ? nlohmann::json() : nlohmann::json(m.absent_reason)}};
}

}  // namespace raven::worlds
