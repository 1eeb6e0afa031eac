// The health monitor's decisions (formation/health.h): thresholds,
// hysteresis, dwell, and what a non-finite estimate does.
#include "formation/health.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace raven::formation {
namespace {

constexpr double kRate = 100.0;  // Hz, the controller rate of the built-in worlds

// Feeds lambda_hat(t) at kRate over [0, t_end] and returns the decisions.
std::vector<HealthDecision> Feed(const HealthConfig& cfg, const std::function<double(double)>& lambda_hat, double t_end,
                                 HealthState* out = nullptr) {
  HealthState s;
  std::vector<HealthDecision> d;
  for (long k = 0; k <= std::lround(t_end * kRate); ++k) {
    const double t = k / kRate;
    if (auto e = UpdateHealth(cfg, s, t, lambda_hat(t))) d.push_back(*e);
  }
  if (out) *out = s;
  return d;
}

TEST(Health, AHealthyEstimateWithNoiseNeverDecides) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 0.005);
  const HealthConfig cfg;
  // Noise of 0.005 about 0.998 stays far above 0.95 (10 sigma).
  EXPECT_TRUE(Feed(
                  cfg, [&](double) { return 0.998 + n(rng); }, 600.0)
                  .empty());
}

TEST(Health, ALossIsDecidedWhenTheDwellHasPassedWithTheEstimateThatDecided) {
  const HealthConfig cfg;  // below 0.95 for 0.5 s
  // The estimate falls linearly from 1 at t = 10 s to 0.8 at t = 12 s: it
  // crosses 0.95 at 10.5 s, so the decision is at 11.0 s.
  const auto d = Feed(
      cfg, [](double t) { return t < 10 ? 1.0 : std::max(0.8, 1.0 - 0.1 * (t - 10)); }, 30.0);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_TRUE(d[0].degraded);
  EXPECT_NEAR(d[0].since_s, 10.51, 1e-9);  // the first sample strictly below 0.95
  EXPECT_NEAR(d[0].t_s, 11.01, 1e-9);
  EXPECT_NEAR(d[0].lambda_hat, 1.0 - 0.1 * 1.01, 1e-12);
}

TEST(Health, ADipShorterThanTheDwellDecidesNothing) {
  const HealthConfig cfg;
  // Below the threshold at the samples 5.00 .. 5.49 s and 8.00 .. 8.49 s:
  // runs of 0.49 s each, shorter than the dwell of 0.5 s.
  auto dip = [](double t) { return (t > 4.995 && t < 5.495) || (t > 7.995 && t < 8.495) ? 0.5 : 1.0; };
  EXPECT_TRUE(Feed(cfg, dip, 20.0).empty());
  // One sample more (5.00 .. 5.50 s) is a run of 0.5 s: decided at 5.50 s.
  auto longer = [](double t) { return t > 4.995 && t < 5.505 ? 0.5 : 1.0; };
  const auto d = Feed(cfg, longer, 20.0);
  ASSERT_EQ(d.size(), 2u);
  EXPECT_TRUE(d[0].degraded);
  EXPECT_NEAR(d[0].t_s, 5.5, 1e-9);
  // Back at 1 from 5.51 s: healthy again after the clearing dwell of 2 s.
  EXPECT_FALSE(d[1].degraded);
  EXPECT_NEAR(d[1].t_s, 7.51, 1e-9);
}

TEST(Health, InsideTheBandTheLastDecisionStands) {
  const HealthConfig cfg;  // 0.95 .. 0.97
  // Degraded at 0.9, then the estimate recovers to 0.96: between the
  // thresholds it stays degraded; over 0.97 for 2 s it is cleared.
  auto est = [](double t) { return t < 5 ? 1.0 : t < 10 ? 0.9 : t < 30 ? 0.96 : 0.99; };
  HealthState s;
  const auto d = Feed(cfg, est, 40.0, &s);
  ASSERT_EQ(d.size(), 2u);
  EXPECT_TRUE(d[0].degraded);
  EXPECT_NEAR(d[0].t_s, 5.5, 1e-9);
  EXPECT_FALSE(d[1].degraded);
  EXPECT_NEAR(d[1].since_s, 30.0, 1e-9);
  EXPECT_NEAR(d[1].t_s, 32.0, 1e-9);
  EXPECT_FALSE(s.degraded);
  // And a vehicle that never leaves the band is never decided healthy.
  const auto stuck = Feed(
      cfg, [](double t) { return t < 5 ? 0.9 : 0.96; }, 100.0);
  ASSERT_EQ(stuck.size(), 1u);
  EXPECT_TRUE(stuck[0].degraded);
}

TEST(Health, ANonFiniteEstimateRestartsTheDwell) {
  const HealthConfig cfg;
  // Below the threshold from 5 s, but a NaN at 5.3 s: the 0.5 s run
  // starts again at 5.31 s, so the decision comes at 5.81 s.
  auto est = [](double t) { return t < 5 ? 1.0 : std::abs(t - 5.3) < 1e-9 ? NAN : 0.9; };
  const auto d = Feed(cfg, est, 10.0);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_NEAR(d[0].since_s, 5.31, 1e-9);
  EXPECT_NEAR(d[0].t_s, 5.81, 1e-9);
}

TEST(Health, AZeroDwellDecidesAtTheFirstSampleBelow) {
  HealthConfig cfg;
  cfg.dwell_s = 0.0;
  const auto d = Feed(
      cfg, [](double t) { return t < 3 ? 1.0 : 0.94; }, 5.0);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_NEAR(d[0].t_s, 3.0, 1e-9);
}

TEST(Health, BadConfigurationsNameTheirField) {
  auto message = [](HealthConfig c) {
    try {
      c.validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  HealthConfig c;
  EXPECT_EQ(message(c), "");
  c.degraded_below = 0.0;
  EXPECT_EQ(message(c).rfind("degraded_below: must be in (0, 1), got 0", 0), 0u) << message(c);
  c = HealthConfig{};
  c.healthy_above = 0.9;  // under degraded_below
  EXPECT_EQ(message(c).rfind("healthy_above: must be in (degraded_below = 0.95, 1], got 0.9", 0), 0u) << message(c);
  c = HealthConfig{};
  c.healthy_above = 1.2;
  EXPECT_NE(message(c).find("healthy_above"), std::string::npos);
  c = HealthConfig{};
  c.dwell_s = NAN;
  EXPECT_EQ(message(c).rfind("dwell_s: must be >= 0 and finite", 0), 0u) << message(c);
  c = HealthConfig{};
  c.clear_dwell_s = -1;
  EXPECT_EQ(message(c).rfind("clear_dwell_s: must be >= 0 and finite", 0), 0u) << message(c);
  c = HealthConfig{};
  c.track_error_above_m = 0.0;
  EXPECT_EQ(message(c).rfind("track_error_above_m: must be > 0", 0), 0u) << message(c);
  c = HealthConfig{};
  c.track_error_above_m = 0.3;  // the healthy threshold (infinite) above it
  EXPECT_EQ(message(c).rfind("track_error_healthy_m: must be in (0, track_error_above_m = 0.3]", 0), 0u) << message(c);
}

// Feeds a healthy estimate and the tracking error e(t) at kRate.
std::vector<HealthDecision> FeedTrack(const HealthConfig& cfg, const std::function<double(double)>& e, double t_end) {
  HealthState s;
  std::vector<HealthDecision> d;
  for (long k = 0; k <= std::lround(t_end * kRate); ++k) {
    const double t = k / kRate;
    if (auto x = UpdateHealth(cfg, s, t, 1.0, e(t))) d.push_back(*x);
  }
  return d;
}

TEST(Health, AVehicleOffItsCommandIsDegradedEvenWithAHealthyEstimate) {
  HealthConfig cfg;
  cfg.track_error_above_m = 0.3;
  cfg.track_error_healthy_m = 0.15;
  // 0.4 m off from 4 s to 9 s, then 0.2 m (inside the band) to 14 s, then 0.05 m.
  const auto d = FeedTrack(
      cfg, [](double t) { return t < 4    ? 0.05
                                 : t < 9  ? 0.4
                                 : t < 14 ? 0.2
                                          : 0.05; }, 30.0);
  ASSERT_EQ(d.size(), 2u);
  EXPECT_TRUE(d[0].degraded);
  EXPECT_TRUE(d[0].by_track_error);
  EXPECT_NEAR(d[0].t_s, 4.5, 1e-9);  // the dwell from the first sample over 0.3 m
  EXPECT_NEAR(d[0].track_error_m, 0.4, 1e-12);
  EXPECT_FALSE(d[1].degraded);  // only once under 0.15 m for the clear dwell
  EXPECT_NEAR(d[1].t_s, 16.0, 1e-9);
  // Off (the default), the same error decides nothing.
  EXPECT_TRUE(FeedTrack(
                  HealthConfig{}, [](double t) { return t < 4 ? 0.05 : 0.4; }, 30.0)
                  .empty());
}

TEST(Health, AnEstimateBackUpIsNotHealthyWhileTheVehicleIsStillOffItsCommand) {
  HealthConfig cfg;
  cfg.track_error_above_m = 0.3;
  cfg.track_error_healthy_m = 0.15;
  HealthState s;
  std::vector<HealthDecision> d;
  for (long k = 0; k <= 3000; ++k) {
    const double t = k / kRate;
    const double lambda = t < 5 || t > 8 ? 1.0 : 0.8;      // a loss the estimate reports from 5 s to 8 s
    const double e = t < 5 ? 0.05 : t < 20 ? 0.25 : 0.05;  // off its command (inside the band) until 20 s
    if (auto x = UpdateHealth(cfg, s, t, lambda, e)) d.push_back(*x);
  }
  ASSERT_EQ(d.size(), 2u);
  EXPECT_FALSE(d[0].by_track_error);  // the estimate decided
  EXPECT_NEAR(d[0].t_s, 5.5, 1e-9);
  EXPECT_NEAR(d[1].t_s, 22.0, 1e-9);  // cleared only 2 s after the error fell under 0.15 m
}

}  // namespace
}  // namespace raven::formation
