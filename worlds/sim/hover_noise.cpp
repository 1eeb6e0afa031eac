// The dead-zone's flight data: section 3.5 sized each
// dead-zone (3.19) "just larger than the maximum noise value present" from
// "several minutes worth of flight data" in hover. Raven flies that hover:
// the vehicle alone, under the world's dynamics, actuators, rates, sensor
// noise and loop delay, with the baseline loop (3.10) and no failure, and
// records the largest deviation of each of the 16 error components
// e_j = (x_t - x_m)_j from its mean once the start has settled. The result depends only on the
// vehicle and the loop, not on the mission, so it is computed once per
// process for each distinct vehicle and loop (a sweep pays it once), and
// kept in the cache on disk (engine/disk_cache.h) for the next process of
// the same build.
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "engine/disk_cache.h"
#include "worlds/sim/internal/vehicle.h"

namespace raven::worlds {
namespace {

constexpr double kSettleS = 3.0;    // after the calibration, before recording [s]
constexpr double kRecordS = 300.0;  // "several minutes" of hover, at the controller rate [s]
constexpr uint64_t kSeed = 0x3519;  // the hover's own noise stream, not the mission's

// Everything the hover's error depends on, written exactly.
std::string Key(const WorldSpec& w, const VehicleSpec& v) {
  std::ostringstream os;
  os << std::hexfloat;
  const vehicles::QuadrotorParams& p = v.params;
  for (double d : {p.mass_kg, p.Ixx_kgm2, p.Iyy_kgm2, p.Izz_kgm2, p.arm_m, p.rotor_radius_m, p.thrust_to_weight,
                   p.drag_torque_ratio_m, p.rotor_inertia_kgm2, p.motor_tau_s, p.hover_rotor_speed_radps,
                   p.body_height_m, p.onboard_rate_gain, p.onboard_yaw_rate_gain, p.onboard_attitude_gain})
    os << d << ',';
  for (const engine::NoiseConfig* n : {&w.noise.position, &w.noise.attitude, &w.noise.velocity, &w.noise.rate})
    os << n->sigma << ',' << n->bias << ',';
  os << w.dt_s << ',' << w.physics.gravity_mps2 << ',' << w.loop_delay.delay_s << ',' << DesignDelay(w) << ','
     << w.rates.sensor_hz << ',' << w.rates.controller_hz << ',' << static_cast<int>(w.physics.dynamics) << ','
     << w.physics.actuators.saturation << w.physics.actuators.motor_lag << ',' << std::max(v.position_m.z(), 1.0)
     << ',';
  const vehicles::InnerLoopConfig& c = v.controller.inner;
  for (Eigen::Index i = 0; i < c.Q.size(); ++i) os << c.Q[i] << ',';
  os << ';';
  for (Eigen::Index i = 0; i < c.R.size(); ++i) os << c.R[i] << ',';
  os << ';' << c.calibration_s << ',' << c.feed_forward.velocity << ',' << c.predictor;
  return os.str();
}

// The peaks of NoisePeak, kept as the samples come: their sum (the mean,
// summed in the same order), and each component's least and largest value.
// max |x - mean| is max(largest - mean, mean - least) exactly (rounding is
// monotonic and symmetric), so the peaks are bit for bit NoisePeak's of the
// kept samples, in memory that does not grow with the hover's length.
struct PeakAccumulator {
  Eigen::VectorXd sum, lo, hi;
  long long n = 0;
  void add(const Eigen::VectorXd& x) {
    if (n++ == 0) {
      sum = x;
      lo = hi = x;
      return;
    }
    sum += x;
    lo = lo.cwiseMin(x);
    hi = hi.cwiseMax(x);
  }
  Eigen::VectorXd peak() const {
    const Eigen::VectorXd mean = sum / static_cast<double>(n);
    return (hi - mean).cwiseMax(mean - lo);
  }
};

// At most this many physics steps of the hover are flown by `raven
// validate` (about 1 s of CPU). A longer hover (a small dt, a long
// calibration) is flown that far, to check that the vehicle hovers, and
// sized when a run needs it.
constexpr long long kCheckSteps = 400000;
std::atomic<bool> g_checking{false};

// The hover's peaks; empty when only its first `max_steps` steps were flown (max_steps >= 0).
Eigen::VectorXd Fly(const WorldSpec& w, const VehicleSpec& v, long long max_steps) {
  WorldSpec h = w;
  h.name = w.name + "_hover_noise";
  h.seed = kSeed;
  h.obstacles.clear();
  h.failures.clear();
  h.failure_time_where.clear();
  h.formation = FormationSpec{};
  h.inject.clear();
  h.outputs = OutputsSpec{false, false};
  VehicleSpec hv = v;
  hv.position_m = Eigen::Vector3d(0.0, 0.0, std::max(v.position_m.z(), 1.0));
  hv.yaw_rad = 0.0;
  ControllerSpec& cs = hv.controller;
  cs.type = cs.inner.law = "baseline";
  cs.inner.dead_zone = "uniform";  // the baseline does not adapt; no second hover
  cs.commands.clear();
  cs.target_m = hv.position_m;
  cs.target_set = true;
  cs.target_yaw_rad = 0.0;
  h.vehicles = {hv};
  h.listed_vehicles = 1;
  h.duration_s = cs.inner.calibration_s + kSettleS + kRecordS;
  Simulation sim(h);
  PeakAccumulator rec;
  const long every = std::max(1L, std::lround(1.0 / (h.rates.controller_hz * h.dt_s)));
  long k = 0;
  bool cut = false;
  while (sim.time_s() < h.duration_s && !sim.fault() && !sim.crashed(0)) {
    if (max_steps >= 0 && k >= max_steps) {
      cut = true;
      break;
    }
    sim.step();
    if (++k % every == 0 && sim.time_s() > cs.inner.calibration_s + kSettleS) rec.add(sim.inner_state(0)->law.e);
  }
  if (sim.fault() || sim.crashed(0) || (rec.n == 0 && !cut))
    throw std::runtime_error("the no-failure hover that sizes the dead-zones (3.19) did not fly " +
                             std::to_string(kRecordS) + " s; set controller.dead_zone: uniform");
  if (cut) return {};
  return rec.peak();
}

// The peaks written exactly (hexfloat) after their count, for the cache on disk.
std::string Encode(const Eigen::VectorXd& peak) {
  std::ostringstream os;
  os << peak.size() << ':' << std::hexfloat;
  for (Eigen::Index i = 0; i < peak.size(); ++i) os << (i ? "," : "") << peak[i];
  return os.str();
}

// Empty unless `text` is its count, then that many finite, non-negative numbers.
Eigen::VectorXd Decode(const std::string& text) {
  std::vector<double> x;
  const size_t colon = text.find(':');
  if (colon == std::string::npos || colon == 0 || colon > 3) return {};
  size_t count = 0;
  for (size_t i = 0; i < colon; ++i) {
    if (text[i] < '0' || text[i] > '9') return {};
    count = count * 10 + static_cast<size_t>(text[i] - '0');
  }
  const char* p = text.c_str() + colon + 1;
  while (*p) {
    char* end = nullptr;
    const double d = std::strtod(p, &end);
    if (end == p || !std::isfinite(d) || d < 0) return {};
    x.push_back(d);
    p = end;
    if (*p == ',')
      ++p;
    else if (*p)
      return {};
  }
  if (x.empty() || x.size() != count) return {};
  return Eigen::Map<const Eigen::VectorXd>(x.data(), static_cast<Eigen::Index>(x.size()));
}

}  // namespace

void CheckDeadZoneHoversOnly(bool on) { g_checking = on; }

Eigen::VectorXd NoisePeak(const std::vector<Eigen::VectorXd>& e) {
  // About each component's mean: a constant offset (the integrators'
  // share of the hover calibration's trim error, which differs from flight
  // to flight by more than the noise) is a model error the law's bias entry
  // should learn, not noise for the dead-zone to hide.
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(e.front().size());
  for (const auto& x : e) mean += x;
  mean /= static_cast<double>(e.size());
  Eigen::VectorXd peak = Eigen::VectorXd::Zero(mean.size());
  for (const auto& x : e) peak = peak.cwiseMax((x - mean).cwiseAbs());
  return peak;
}

Eigen::VectorXd HoverErrorNoise(const WorldSpec& w, const VehicleSpec& v) {
  static std::mutex mu;
  static std::map<std::string, Eigen::VectorXd> cache;
  const std::string key = Key(w, v);
  {
    std::lock_guard<std::mutex> lock(mu);
    auto it = cache.find(key);
    if (it != cache.end()) return it->second;
  }
  Eigen::VectorXd peak;
  if (auto hit = engine::CacheLoad("hover-noise", key, reinterpret_cast<const void*>(&HoverErrorNoise)))
    peak = Decode(*hit);
  if (peak.size() == 0) {
    peak = Fly(w, v, g_checking.load() ? kCheckSteps : -1);
    if (peak.size() == 0) return peak;  // only checked: the law's design sizes its dead-zones for now
    engine::CacheStore("hover-noise", key, reinterpret_cast<const void*>(&HoverErrorNoise), Encode(peak));
  }
  std::lock_guard<std::mutex> lock(mu);
  cache.emplace(key, peak);
  return peak;
}

}  // namespace raven::worlds
