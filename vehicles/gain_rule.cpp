#include "vehicles/gain_rule.h"

#include <algorithm>
#include <cstdlib>
#include <functional>
#include <cmath>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <vector>

#include "controllers/linalg.h"
#include "engine/disk_cache.h"
#include "engine/format.h"
#include "engine/random.h"

namespace raven::vehicles {
namespace {

enum : int { kX = 0, kVx, kY, kVy, kZ, kVz, kPhi, kP, kTheta, kQ, kPsi, kR };

constexpr double kGrid[] = {1.0, 0.3, 0.1, 0.03, 0.01, 0.003, 0.001, 3e-4, 1e-4};
constexpr double kFailAtS = 1.0;         // the failure case's onset, and the start of the first error window [s]
constexpr double kDurationS = 16.0;      // each test flight [s]
constexpr double kWindowS = 4.0;         // the error windows compared [s]
constexpr double kMaxTiltRad = 0.5;      // beyond it the linear plant says nothing
constexpr double kMaxOffsetM = 10.0;     // from the command: diverged
constexpr double kGrowth = 2.0;          // late RMS error over early RMS error that counts as growing
constexpr double kHoverZ = 1.0;          // the test's altitude [m]
constexpr double kStepOfRmax = 0.1;      // the command step in x, y and z, of r_max [-]
constexpr double kLegS = 2.0;            // each leg of the velocity case's command [s]
constexpr double kMinTestDelayS = 1e-3;  // the test delay's floor: one step of the test plant [s]

// Everything the rule's answer depends on, written exactly.
std::string Key(const InnerLoopModel& m, const NoiseLevels& n) {
  std::ostringstream os;
  os << std::hexfloat;
  const InnerLoopConfig& c = m.config;
  const QuadrotorParams& p = m.rotors.params;
  os << c.law << ',' << c.cmrac_form << ',' << c.reference_model << ',' << c.dead_zone << ',' << c.known_delay
     << c.feed_forward.velocity << c.pause_when_saturated << c.predictor << ',' << c.calibration_s << ',';
  for (double d : {c.gamma_Lambda, c.gamma_c, c.lambda_f, c.theta_max, c.lambda_bar, c.r_max, c.v_max,
                   c.dead_zone_margin, c.dead_zone_sigmas})
    os << d << ',';
  for (double d : {p.mass_kg, p.Ixx_kgm2, p.Iyy_kgm2, p.Izz_kgm2, p.arm_m, p.rotor_radius_m, p.thrust_to_weight,
                   p.drag_torque_ratio_m, p.rotor_inertia_kgm2, p.motor_tau_s, p.hover_rotor_speed_radps,
                   p.body_height_m, p.onboard_rate_gain, p.onboard_yaw_rate_gain, p.onboard_attitude_gain})
    os << d << ',';
  os << m.rotors.g_mps2 << ',' << m.rotors.saturation << m.rotors.motor_lag << ',' << m.dT << ',' << m.delay_s << ',';
  for (double d : {n.position, n.velocity, n.attitude, n.rate, n.sample_s}) os << d << ',';
  auto vec = [&os](const Eigen::MatrixXd& v) {
    for (Eigen::Index i = 0; i < v.size(); ++i) os << v(i) << ',';
    os << ';';
  };
  vec(m.model.K_x);
  vec(m.model.Gamma_theta);
  vec(m.law.robustness.dead_zones);
  os << m.law.robustness.dead_zone;
  return os.str();
}

// The loop with its adaptive gains scaled by f (BGF's bound with them).
InnerLoopModel Scaled(const InnerLoopModel& full, double f) {
  InnerLoopModel m = full;
  m.law.gains.Gamma_theta = full.law.gains.Gamma_theta * f;
  if (m.law.features.bgf) {  // twice ||Gamma(0)||, as CompileInnerLoop sets it
    m.law.forgetting.gamma_0 = 1e300;
    m.model = control::CompileAdaptive(m.law, full.model.plant, full.model.K_x, full.dT);
    m.law.forgetting.gamma_0 = 2.0 * std::max(control::InitialGainNorm(m.law, m.model), 1e-12);
  }
  m.model = control::CompileAdaptive(m.law, full.model.plant, full.model.K_x, full.dT);
  return m;
}

}  // namespace

std::string FlyDesignPlant(const InnerLoopModel& m, const NoiseLevels& noise, double true_delay_s, const Vec4& lambda,
                           double duration_s, double v_step_mps) {
  const QuadrotorParams& P = m.rotors.params;
  const double g = m.rotors.g_mps2, mg = P.mass_kg * g, c = P.drag_torque_ratio_m;
  const HoverModel h = LinearHoverModel(P, g);
  const Eigen::MatrixXd A_rb = h.A_p + h.B_p * OnboardGain(P);  // the rigid body alone: the onboard loop runs below
  const int sub = std::max(1, static_cast<int>(std::lround(m.dT / 1e-3)));
  const double dt = m.dT / sub;
  const control::Zoh z = control::DiscretizeZoh(A_rb, h.B_p, dt);
  const int pd = static_cast<int>(std::lround(true_delay_s / dt));
  const double alpha = (m.rotors.motor_lag && P.motor_tau_s > 0) ? 1.0 - std::exp(-dt / P.motor_tau_s) : 1.0;
  engine::RandomStream rng(0x5afe, "gain_rule");
  const double sig[kDesignStates] = {noise.position, noise.velocity, noise.position, noise.velocity,
                                     noise.position, noise.velocity, noise.attitude, noise.rate,
                                     noise.attitude, noise.rate,     noise.attitude, noise.rate};

  Eigen::VectorXd x = Eigen::VectorXd::Zero(kDesignStates);
  x(kZ) = kHoverZ;
  Vec4 T = Vec4::Constant(mg / 4.0);  // rotor thrusts, healthy (before lambda)
  std::vector<Vec4> ring(static_cast<size_t>(pd + 1), T);
  // The excitation: a command step of a tenth of r_max in x, y and z at
  // kFailAtS (the adaptation must meet a reference change, not only the
  // noise); or, with v_step_mps, a command that moves along the horizontal
  // diagonal at v_step / 2 for kLegS, back at v_step / 2 for kLegS, and
  // stops, its velocity fed forward as a moving waypoint's: velocity steps
  // of v_step / 2, v_step and v_step / 2.
  const double step = kStepOfRmax * m.config.r_max;
  const Eigen::Vector4d cmd0(0.0, 0.0, kHoverZ, 0.0), cmd1(step, step, kHoverZ + step, 0.0);
  const double v_axis = 0.5 * v_step_mps / std::sqrt(2.0);  // per axis, v_step / 2 along the diagonal
  auto command = [&](double t, Eigen::Vector2d& v) -> Eigen::Vector4d {
    v.setZero();
    if (t < kFailAtS) return cmd0;
    if (v_step_mps <= 0.0) return cmd1;
    const double u = t - kFailAtS;
    const double along = u < kLegS ? u : u < 2.0 * kLegS ? 2.0 * kLegS - u : 0.0;  // leg time out and back
    if (u < kLegS)
      v.setConstant(v_axis);
    else if (u < 2.0 * kLegS)
      v.setConstant(-v_axis);
    return Eigen::Vector4d(v_axis * along, v_axis * along, kHoverZ, 0.0);
  };
  InnerLoopState s = MakeInnerLoopState(m, Eigen::Vector4d(0.0, 0.0, kHoverZ, 0.0));
  const long steps = std::lround(duration_s / m.dT);
  // The motion capture's samples, held between them at the world's period
  // (at least every step).
  const long hold = std::max(1L, std::lround(noise.sample_s / m.dT));
  Measurement meas;
  double early = 0.0, late = 0.0;
  long n_early = 0, n_late = 0, tick = 0;
  for (long k = 0; k < steps; ++k) {
    const double t = k * m.dT;
    if (k % hold == 0) {
      meas.t_s = t;
      Eigen::VectorXd y = x;
      for (int i = 0; i < kDesignStates; ++i)
        if (sig[i] > 0) y(i) += sig[i] * rng.gaussian();
      meas.p_W = Eigen::Vector3d(y(kX), y(kY), y(kZ));
      meas.v_W = Eigen::Vector3d(y(kVx), y(kVy), y(kVz));
      meas.rpy = Eigen::Vector3d(y(kPhi), y(kTheta), y(kPsi));
      meas.w_B = Eigen::Vector3d(y(kP), y(kQ), y(kR));
    }
    Eigen::Vector2d cmd_v;
    const Eigen::Vector4d cmd = command(t, cmd_v);
    const Vec4 U = UpdateInnerLoop(m, s, meas, cmd, cmd_v, t);
    if (!U.allFinite()) return "non-finite command";
    const Vec4 T_cmd = Mix(m.rotors, U);
    const Vec4 lam = t >= kFailAtS ? lambda : Vec4::Ones();
    for (int j = 0; j < sub; ++j, ++tick) {
      ring[static_cast<size_t>(tick % (pd + 1))] = T_cmd;
      const Vec4 T_del = ring[static_cast<size_t>((tick + 1) % (pd + 1))];  // issued pd physics steps ago
      Vec4 T_on = OnboardDamping(m.rotors, T_del, Eigen::Vector3d(x(kP), x(kQ), x(kR)), x(kPhi), x(kTheta));
      if (m.rotors.saturation) T_on = T_on.cwiseMax(0.0).cwiseMin(m.rotors.max_thrust_N);
      T += alpha * (T_on - T);
      const Vec4 Ue = Unmix(m.rotors, lam.cwiseProduct(T));
      const Eigen::Vector4d u(Ue[0] - mg, Ue[1], Ue[2], c > 0 ? Ue[3] / c : 0.0);
      x = z.Phi * x + z.Gamma * u;
    }
    if (!x.allFinite()) return "non-finite state";
    if (std::max(std::abs(x(kPhi)), std::abs(x(kTheta))) > kMaxTiltRad) return "tilt beyond 0.5 rad";
    if (Eigen::Vector3d(x(kX) - cmd[0], x(kY) - cmd[1], x(kZ) - cmd[2]).norm() > kMaxOffsetM)
      return "more than 10 m off its command";
    const double e2 = s.law.e.size() ? s.law.e.squaredNorm() : 0.0;
    if (t >= kFailAtS && t < kFailAtS + kWindowS) early += e2, ++n_early;
    if (t >= duration_s - kWindowS) late += e2, ++n_late;
  }
  const double rms_early = std::sqrt(early / std::max(1L, n_early)), rms_late = std::sqrt(late / std::max(1L, n_late));
  // The error after the step must not grow; after a failure it holds the
  // integrators' new trim, and the bounds above judge it.
  if (lambda.minCoeff() == 1.0 && rms_late > kGrowth * rms_early + 1e-6) return "model-following error growing";
  return "";
}

GainRuleResult SafeGainFraction(const InnerLoopModel& full, const NoiseLevels& noise) {
  static std::mutex mu;
  static std::map<std::string, GainRuleResult> cache;
  const std::string key = Key(full, noise);
  {
    const std::lock_guard<std::mutex> lock(mu);
    if (auto it = cache.find(key); it != cache.end()) return it->second;
  }
  GainRuleResult r;
  // The key is long (it holds the gains and dead-zones); the cache on disk
  // takes its hash, the text stored beside the result checks it.
  const std::string disk_key = std::to_string(std::hash<std::string>{}(key));
  const void* code = reinterpret_cast<const void*>(&SafeGainFraction);
  if (auto hit = engine::CacheLoad("gain-rule", disk_key, code)) {
    std::istringstream is(*hit);
    std::string k, f, d, l, c, v;
    if (std::getline(is, k) && k == key && std::getline(is, f) && std::getline(is, d) && std::getline(is, l) &&
        std::getline(is, c) && std::getline(is, v)) {
      r.fraction = std::strtod(f.c_str(), nullptr);
      r.test_delay_s = std::strtod(d.c_str(), nullptr);
      r.test_lambda = std::strtod(l.c_str(), nullptr);
      r.test_collective = std::strtod(c.c_str(), nullptr);
      r.test_v_step = std::strtod(v.c_str(), nullptr);
      std::getline(is, r.why);
      const std::lock_guard<std::mutex> lock(mu);
      cache.emplace(key, r);
      return r;
    }
  }
  // Twice a zero delay is no margin at all: a world without a delay is
  // tested at one step of the test plant, the smallest delay it can hold,
  // as well as at none (measured: without the floor the rule passed 0.3 of
  // (3.23) for CMRAC on a T/W 5.5 vehicle whose loop then rang at 10 Hz
  // under (3.1) and Bullet and spun up in yaw; with the floor alone it
  // passed fractions that failed at no delay, vehicles/INNER_LOOPS.md).
  r.test_delay_s = std::max(2.0 * full.delay_s, kMinTestDelayS);
  const bool also_undelayed = full.delay_s == 0.0;
  const double tw = full.rotors.params.thrust_to_weight;
  // The failure cases: one rotor at the most severe loss the vehicle holds
  // its heading through (lambda = 1.25 / (T/W)), and every rotor at the
  // most severe collective loss it still hovers through with margin (the
  // same 1.25 / (T/W)), each halved toward 1 (at most three times) until
  // the loop without adaptation (a vanishing fraction) flies it: a loss the
  // baseline does not fly on this linear plant judges nothing of the
  // adaptation. A case none of whose losses the baseline flies is left out.
  const double worst = std::clamp(1.25 / tw, full.config.lambda_bar, 0.9);
  const InnerLoopModel base = Scaled(full, 1e-9);
  auto flown_by_baseline = [&](bool one_rotor) -> std::optional<Vec4> {
    double lam = worst;
    for (int i = 0; i < 4; ++i, lam = 0.5 * (1.0 + lam)) {
      const Vec4 l = one_rotor ? Vec4(lam, 1.0, 1.0, 1.0) : Vec4::Constant(lam);
      if (FlyDesignPlant(base, noise, r.test_delay_s, l, kDurationS).empty()) return l;
    }
    return std::nullopt;
  };
  struct Case {
    Vec4 lambda;
    double v_step;
  };
  std::vector<Case> cases = {{Vec4::Ones(), 0.0}};
  r.test_lambda = 1.0;
  if (auto l = flown_by_baseline(true)) cases.push_back({*l, 0.0}), r.test_lambda = (*l)[0];
  if (auto l = flown_by_baseline(false)) cases.push_back({*l, 0.0}), r.test_collective = (*l)[0];
  // The world's largest step in the command's velocity (a tour's corner, a
  // formation's omega r), halved (at most three times) until the baseline
  // flies it on this plant, as the failures are.
  r.test_v_step = 0.0;
  double v = full.config.v_max;
  for (int i = 0; v > 0.0 && i < 4; ++i, v *= 0.5)
    if (FlyDesignPlant(base, noise, r.test_delay_s, Vec4::Ones(), kDurationS, v).empty()) {
      cases.push_back({Vec4::Ones(), v});
      r.test_v_step = v;
      break;
    }
  r.fraction = -1.0;
  for (double f : kGrid) {
    const InnerLoopModel m = Scaled(full, f);
    std::string why;
    for (const Case& c : cases) {
      if (!why.empty()) break;
      why = FlyDesignPlant(m, noise, r.test_delay_s, c.lambda, kDurationS, c.v_step);
      if (why.empty() && also_undelayed) {
        why = FlyDesignPlant(m, noise, 0.0, c.lambda, kDurationS, c.v_step);
        if (!why.empty()) why += " (at no delay)";
      }
      if (!why.empty() && c.v_step > 0.0) why += " (velocity step " + engine::Significant(c.v_step, 3) + " m/s)";
    }
    if (why.empty()) {
      r.fraction = f;
      break;
    }
    std::ostringstream os;
    os << "at " << f << " of (3.23): " << why;
    r.why = os.str();
  }
  if (r.fraction < 0.0) {  // none flew: no adaptation is the safe default
    r.fraction = 0.0;
    r.why = "no fraction passed, adaptation off; " + r.why;
  }
  {
    std::ostringstream os;
    os << std::hexfloat << key << '\n'
       << r.fraction << '\n'
       << r.test_delay_s << '\n'
       << r.test_lambda << '\n'
       << r.test_collective << '\n'
       << r.test_v_step << '\n'
       << r.why;
    engine::CacheStore("gain-rule", disk_key, code, os.str());
  }
  const std::lock_guard<std::mutex> lock(mu);
  cache.emplace(key, r);
  return r;
}

}  // namespace raven::vehicles
