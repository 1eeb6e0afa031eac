// Loops designed for the delay they fly with: the predictor's design, the
// gain rule's definition, the formation start's ramp, and the default
// world's flight without a failure. Behaviour, not figures.
#include <algorithm>
#include <cmath>
#include <complex>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "vehicles/gain_rule.h"
#include "vehicles/inner_loop.h"
#include "worlds/sim/simulation.h"

namespace raven::worlds {
namespace {

const std::string kDefault = std::string(RAVEN_SOURCE_ROOT) + "/worlds/default.yaml";
constexpr double kDeg = M_PI / 180.0;

WorldSpec Default(std::vector<std::string> sets) { return LoadScenario(kDefault, sets); }

// The compiled loop of vehicle 0 of the default world with `sets`.
vehicles::InnerLoopModel Compiled(const std::vector<std::string>& sets) {
  Simulation sim(Default(sets));
  return *sim.inner_model(0);
}

// Half-cycles of the longest oscillation in `a` [rad]: the signal minus its
// centred 0.4 s moving average, its successive extrema of alternating sign
// beyond `threshold` and less than 1 s apart. A slow manoeuvre (the circle's
// 0.08 Hz) passes the average; a 1-5 Hz ring does not.
int LongestRingHalfCycles(const std::vector<double>& t, const std::vector<double>& a, double threshold) {
  const size_t n = a.size();
  if (n < 3) return 0;
  const double dt = t[1] - t[0];
  const int W = std::max(1, static_cast<int>(0.2 / dt));
  std::vector<double> hp(n);
  for (size_t i = 0; i < n; ++i) {
    const size_t lo = i >= static_cast<size_t>(W) ? i - W : 0, hi = std::min(n - 1, i + W);
    double s = 0;
    for (size_t j = lo; j <= hi; ++j) s += a[j];
    hp[i] = a[i] - s / static_cast<double>(hi - lo + 1);
  }
  int best = 0, run = 0, last = 0;
  double last_t = -1e9;
  for (size_t i = 1; i + 1 < n; ++i) {
    const bool extremum = (hp[i] > hp[i - 1] && hp[i] >= hp[i + 1]) || (hp[i] < hp[i - 1] && hp[i] <= hp[i + 1]);
    if (!extremum || std::abs(hp[i]) <= threshold) continue;
    const int sign = hp[i] > 0 ? 1 : -1;
    run = (sign == -last && t[i] - last_t < 1.0) ? run + 1 : 1;
    last = sign;
    last_t = t[i];
    best = std::max(best, run);
  }
  return best;
}

struct Flown {
  double max_tilt_rad = 0;
  int ring_half_cycles = 0;
};

Flown FlyAndMeasure(const std::vector<std::string>& sets) {
  Simulation sim(Default(sets));
  const RunSummary s = sim.run();
  EXPECT_FALSE(s.fault);
  Flown f;
  for (size_t i = 0; i < s.vehicles.size(); ++i) {
    EXPECT_FALSE(s.vehicles[i].down) << s.vehicles[i].name;
    std::vector<double> t, roll, pitch;
    for (const TraceSample& x : sim.trace(static_cast<int>(i))) {
      t.push_back(x.t);
      roll.push_back(x.rpy.x());
      pitch.push_back(x.rpy.y());
      f.max_tilt_rad = std::max({f.max_tilt_rad, std::abs(x.rpy.x()), std::abs(x.rpy.y())});
    }
    for (const auto* a : {&roll, &pitch})
      f.ring_half_cycles = std::max(f.ring_half_cycles, LongestRingHalfCycles(t, *a, 0.3 * kDeg));
  }
  return f;
}

// The closed loop of the default world's design model with its 40 ms in
// it: stable, and every mode damped at least 0.5 (raven design's table).
TEST(DelayDesign, DefaultWorldsDesignWithItsDelayIsStableAndEveryModeDampedAtLeastHalf) {
  for (const char* law : {"baseline", "mrac", "cmrac"}) {
    const vehicles::InnerLoopModel m = Compiled({std::string("vehicles.0.controller.type=") + law});
    ASSERT_TRUE(m.predictive) << law;
    EXPECT_EQ(m.p, 4) << law;  // 40 ms at 100 Hz
    const Eigen::VectorXcd z = vehicles::DesignClosedLoopPoles(m);
    EXPECT_EQ(z.size(), m.model.n + 4 * m.p);
    int modes = 0;
    for (Eigen::Index k = 0; k < z.size(); ++k) {
      EXPECT_LT(std::abs(z(k)), 1.0) << law;
      if (std::abs(z(k)) < 1e-2) continue;  // the delay buffer's, dead-beat
      const std::complex<double> s = std::log(z(k)) / m.dT;
      ++modes;
      EXPECT_GE(-s.real() / std::abs(s), 0.5) << law << ": mode " << s;
    }
    EXPECT_GE(modes, m.model.n - 1) << law;
  }
}

// The prediction is exact on the design plant: Phi^p x_k + G_u [u_(k-p) ..
// u_(k-1)] + G_r r is the state p steps on, under the inputs already issued.
TEST(DelayDesign, ThePredictionIsThePlantStateTheDelayAhead) {
  const vehicles::InnerLoopModel m = Compiled({});
  ASSERT_TRUE(m.predictive);
  const int n = static_cast<int>(m.Phi.rows());
  Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(n, -0.3, 0.4);
  const Eigen::Vector4d r(0.2, -0.1, 1.1, 0.05);
  Eigen::MatrixXd u(4, m.p);
  for (int i = 0; i < m.p; ++i) u.col(i) = Eigen::Vector4d(0.3 - 0.1 * i, 0.01 * i, -0.02, 0.005 * (i - 1));
  Eigen::VectorXd predicted = m.Phi_p * x + m.G_r * r;
  for (int i = 0; i < m.p; ++i) predicted += m.G_u.middleCols(4 * i, 4) * u.col(i);
  for (int i = 0; i < m.p; ++i) x = m.Phi * x + m.Gam * u.col(i) + m.Gam_r * r;
  EXPECT_LT((predicted - x).lpNorm<Eigen::Infinity>(), 1e-9 * (1.0 + x.lpNorm<Eigen::Infinity>()));
}

// The rule's result is what its definition says: the fraction it picks
// flies every one of its test cases on the design plant at twice the delay,
// and the next larger fraction of its grid fails one of them.
TEST(DelayDesign, TheGainRulesFractionFliesItsTestsAndTheNextLargerDoesNot) {
  for (const char* law : {"mrac", "cmrac"}) {
    const std::string type = std::string("vehicles.0.controller.type=") + law;
    const vehicles::InnerLoopModel chosen = Compiled({type});
    const double f = chosen.gain_fraction;
    ASSERT_GT(f, 0.0) << law;
    ASSERT_LT(f, 1.0) << law;
    EXPECT_DOUBLE_EQ(chosen.gain_test_delay_s, 2.0 * chosen.delay_s) << law;
    const double next = std::abs(std::log10(f) - std::round(std::log10(f))) < 1e-9 ? 3.0 * f : f / 0.3;
    const WorldSpec spec = Default({type});
    const vehicles::NoiseLevels nl{spec.noise.position.sigma, spec.noise.velocity.sigma, spec.noise.attitude.sigma,
                                   spec.noise.rate.sigma, 1.0 / spec.rates.sensor_hz};
    std::vector<vehicles::Vec4> cases = {vehicles::Vec4::Ones()};
    if (chosen.gain_test_lambda < 1) cases.push_back(vehicles::Vec4(chosen.gain_test_lambda, 1, 1, 1));
    if (chosen.gain_test_collective < 1) cases.push_back(vehicles::Vec4::Constant(chosen.gain_test_collective));
    // The formation's slots move at omega r, and f's fed-forward rate by up
    // to r bias_rate more: the velocity case flies the sum, halved as the
    // failures are until the baseline flies it.
    const formation::CircleConfig& cc = spec.formation.circle;
    ASSERT_TRUE(cc.bias_velocity);
    const double v_step = std::abs(cc.omega_radps) * cc.radius_m +
                          std::min(cc.bias_rate_radps, 2 * std::abs(cc.omega_radps)) * cc.radius_m;
    ASSERT_GT(chosen.gain_test_v_step, 0.0) << law;
    const double halvings = std::log2(v_step / chosen.gain_test_v_step);
    EXPECT_NEAR(halvings, std::round(halvings), 1e-9) << law;
    EXPECT_GE(std::round(halvings), 0.0) << law;
    auto fly = [&](double fraction) {
      const vehicles::InnerLoopModel m = Compiled({type, "vehicles.0.controller.gain_rule=false",
                                                   "vehicles.0.controller.gain_scale=" + std::to_string(fraction)});
      std::string why;
      for (const auto& l : cases)
        if (why.empty()) why = vehicles::FlyDesignPlant(m, nl, chosen.gain_test_delay_s, l, 16.0);
      if (why.empty())
        why = vehicles::FlyDesignPlant(m, nl, chosen.gain_test_delay_s, vehicles::Vec4::Ones(), 16.0,
                                       chosen.gain_test_v_step);
      return why;
    };
    EXPECT_EQ(fly(f), "") << law << " at " << f;
    EXPECT_NE(fly(next), "") << law << " at " << next;
    // gain_scale multiplies the rule's result.
    const vehicles::InnerLoopModel doubled = Compiled({type, "vehicles.0.controller.gain_scale=2"});
    EXPECT_DOUBLE_EQ(doubled.gain_fraction, f);
    EXPECT_LT((doubled.law.gains.Gamma_theta.diagonal() - 2.0 * chosen.law.gains.Gamma_theta.diagonal()).norm(),
              1e-12 * chosen.law.gains.Gamma_theta.diagonal().norm());
  }
}

// More delay leaves less room for adaptation: the rule's fraction does not
// grow with the world's delay.
TEST(DelayDesign, TheGainRulesFractionDoesNotGrowWithTheDelay) {
  double previous = 1.0;
  for (const char* delay : {"0.01", "0.02", "0.04", "0.06"}) {
    const double f = Compiled({"vehicles.0.controller.type=mrac", std::string("delay=") + delay}).gain_fraction;
    EXPECT_LE(f, previous) << "delay " << delay;
    EXPECT_GT(f, 0.0) << "delay " << delay;
    previous = f;
  }
}

// The formation start ramps the slots' velocity: the command's acceleration
// stays within what the vehicles fly without a large tilt, where the step
// (ramp 0) asks for the whole slot speed in one step.
TEST(DelayDesign, TheFormationStartRampsTheSlotsVelocity) {
  auto peak_command_acceleration = [](const std::string& ramp) {
    Simulation sim(Default({"failures=[]", "duration=8", "formation.ramp=" + ramp}));
    sim.run();
    double peak = 0.0;
    const auto& tr = sim.trace(0);
    for (size_t k = 2; k < tr.size(); ++k) {
      const double h = tr[k].t - tr[k - 1].t;
      const Eigen::Vector2d a =
          (tr[k].cmd.head<2>() - 2.0 * tr[k - 1].cmd.head<2>() + tr[k - 2].cmd.head<2>()) / (h * h);
      peak = std::max(peak, a.norm());
    }
    return peak;
  };
  const double ramped = peak_command_acceleration("3");
  const double stepped = peak_command_acceleration("0");
  // The slot speed is omega r = 0.6 m/s: its centripetal 0.3 m/s^2 plus the
  // smoothstep's 1.5 * 0.6 / 3 = 0.3 m/s^2.
  EXPECT_LT(ramped, 1.0);
  EXPECT_GT(stepped, 10.0);
}

// The default world without a failure: every vehicle's roll and pitch
// within 3 deg for the whole run, the mission start included, and no
// oscillation longer than two cycles, for the baseline and every adaptive
// law at its defaults. Without the predictor and the ramp the same loop
// rings (the check tells the two apart).
TEST(DelayDesign, DefaultWorldWithoutAFailureStaysLevelAndDoesNotRing) {
  for (const char* law : {"baseline", "mrac", "cmrac", "apc", "bgf", "capc", "tdr"}) {
    const Flown f = FlyAndMeasure({"failures=[]", std::string("vehicles.0.controller.type=") + law});
    EXPECT_LE(f.max_tilt_rad, 3.0 * kDeg) << law;
    EXPECT_LE(f.ring_half_cycles, 4) << law;
  }
  const Flown old = FlyAndMeasure({"failures=[]", "vehicles.0.controller.predictor=false", "formation.ramp=0"});
  EXPECT_GT(old.max_tilt_rad, 3.0 * kDeg);
  EXPECT_GT(old.ring_half_cycles, 4);
}

}  // namespace
}  // namespace raven::worlds
