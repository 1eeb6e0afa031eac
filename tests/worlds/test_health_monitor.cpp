// The health monitor (key health; formation/health.h) on flown
// missions: it decides a 50% loss within a documented time, only for the
// vehicle that lost it, and never decides anything in the built-in worlds'
// no-failure missions, over 10 seeds, with MRAC or CMRAC on every vehicle.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "worlds/sim/simulation.h"

namespace raven::worlds {
namespace {

std::string World(const std::string& name) { return std::string(RAVEN_SOURCE_ROOT) + "/worlds/" + name; }

// Flies the world to its end (or the watchdog's stop) and returns its events.
std::vector<Event> Fly(const WorldSpec& w) {
  Simulation sim(w);
  while (sim.time_s() < w.duration_s - 1e-9 && !sim.fault()) sim.step();
  EXPECT_FALSE(sim.fault()) << w.name;
  return sim.events();
}

// The law set on every vehicle the file lists, the monitor on. The monitor
// is judged on loops of fixed gains, 0.1 of (3.23) (the gain rule's
// default for circle_pillar, 0.03 for MRAC, reads the loss more slowly: the
// half-lost rotor is decided 2.8 s after the failure).
std::vector<std::string> Overrides(const std::string& file, const std::string& law) {
  const WorldSpec plain = LoadScenario(World(file));
  std::vector<std::string> o{"health={}"};
  for (int i = 0; i < plain.listed_vehicles; ++i) {
    const std::string c = "vehicles." + std::to_string(i) + ".controller.";
    o.push_back(c + "type=" + law);
    o.push_back(c + "gain_rule=false");
    o.push_back(c + "gain_scale=0.1");
  }
  return o;
}

// The pillar mission with half of q1's rotor 3 lost at theta_fail, MRAC on
// q1 (its implied estimate settles at 0.857 against the truth 0.875, and
// crosses 0.95 0.80 s after the failure): decided 1.30 s after it, with the
// default 0.5 s dwell. The bound below is that figure with 0.5 s to spare.
TEST(HealthMonitor, AHalfLostRotorIsDecidedWithinTwoSecondsForThatVehicleOnly) {
  std::vector<std::string> o = Overrides("circle_pillar.yaml", "mrac");
  o.push_back("failures.0.lambda=0.5");
  const std::vector<Event> events = Fly(LoadScenario(World("circle_pillar.yaml"), o));
  double failure = NAN;
  std::vector<Event> health;
  for (const Event& e : events) {
    if (e.kind == "failure") failure = e.t_s;
    if (e.kind == "health") health.push_back(e);
  }
  ASSERT_FALSE(std::isnan(failure));
  ASSERT_EQ(health.size(), 1u);
  EXPECT_EQ(health[0].vehicle, "q1");
  EXPECT_EQ(health[0].detail.rfind("degraded: lambda_hat 0.9", 0), 0u) << health[0].detail;
  EXPECT_GT(health[0].t_s, failure + 0.5);  // at least the dwell after the failure
  EXPECT_LT(health[0].t_s, failure + 1.8);
}

// And the summary carries the figures: the delay, no false detection.
TEST(HealthMonitor, TheSummaryGivesTheDetectionDelayAndTheFalseDetections) {
  std::vector<std::string> o = Overrides("circle_pillar.yaml", "mrac");
  o.push_back("failures.0.lambda=0.5");
  Simulation sim(LoadScenario(World("circle_pillar.yaml"), o));
  const nlohmann::json j = sim.run(RunOptions{}).to_json();
  ASSERT_TRUE(j.contains("health"));
  EXPECT_EQ(j["health"]["false_detections"], 0);
  const nlohmann::json& q1 = j["health"]["vehicles"][0];
  EXPECT_EQ(q1["name"], "q1");
  EXPECT_GT(q1["detection_delay_s"].get<double>(), 0.5);
  EXPECT_LT(q1["detection_delay_s"].get<double>(), 1.8);
  EXPECT_TRUE(j["health"]["vehicles"][1]["first_degraded_s"].is_null());
  // Without the key the summary is as before.
  Simulation plain(LoadScenario(World("circle_pillar.yaml")));
  EXPECT_FALSE(plain.run(RunOptions{}).to_json().contains("health"));
}

// No failure: never a decision, in any built-in world, with either law, over 10 seeds.
void NeverInNoFailureMissions(const std::string& file) {
  for (const std::string law : {"mrac", "cmrac"})
    for (int seed = 1; seed <= 10; ++seed) {
      std::vector<std::string> o = Overrides(file, law);
      o.push_back("failures=[]");
      o.push_back("seed=" + std::to_string(seed));
      for (const Event& e : Fly(LoadScenario(World(file), o)))
        EXPECT_NE(e.kind, "health") << file << " " << law << " seed " << seed << ": " << e.vehicle << " " << e.detail;
    }
}

TEST(HealthMonitor, NeverDecidesWithoutAFailure_ch3_climb_failure) {
  NeverInNoFailureMissions("ch3_climb_failure.yaml");
}
TEST(HealthMonitor, NeverDecidesWithoutAFailure_ch3_hover_failure) {
  NeverInNoFailureMissions("ch3_hover_failure.yaml");
}
TEST(HealthMonitor, NeverDecidesWithoutAFailure_ch3_hover_failure_50) {
  NeverInNoFailureMissions("ch3_hover_failure_50.yaml");
}
TEST(HealthMonitor, NeverDecidesWithoutAFailure_ch5_altitude_regulation) {
  NeverInNoFailureMissions("ch5_altitude_regulation.yaml");
}
TEST(HealthMonitor, NeverDecidesWithoutAFailure_ch5_altitude_steps) {
  NeverInNoFailureMissions("ch5_altitude_steps.yaml");
}
TEST(HealthMonitor, NeverDecidesWithoutAFailure_circle_pillar) { NeverInNoFailureMissions("circle_pillar.yaml"); }
TEST(HealthMonitor, NeverDecidesWithoutAFailure_circle_pillar_flight) {
  NeverInNoFailureMissions("circle_pillar_flight.yaml");
}
TEST(HealthMonitor, NeverDecidesWithoutAFailure_default) { NeverInNoFailureMissions("default.yaml"); }
TEST(HealthMonitor, NeverDecidesWithoutAFailure_hover) { NeverInNoFailureMissions("hover.yaml"); }
TEST(HealthMonitor, NeverDecidesWithoutAFailure_margin_hover) { NeverInNoFailureMissions("margin_hover.yaml"); }

// worlds/health_aware.yaml with its own monitor (the tracking error on at
// 0.3 m) and its retire policy: no decision and no mission action without a
// failure, for every inner loop (the baseline too: the tracking error is
// what can find it degraded), both outer loops and 10 seeds.
TEST(HealthMonitor, NeverDecidesWithoutAFailure_health_aware) {
  for (const std::string law : {"baseline", "mrac", "cmrac"})
    for (const char* outer : {"false", "true"})
      for (int seed = 1; seed <= 10; ++seed) {
        const std::vector<std::string> o{"failures=[]", "seed=" + std::to_string(seed),
                                         "vehicles.0.controller.type=" + law,
                                         std::string("formation.adaptive=") + outer};
        for (const Event& e : Fly(LoadScenario(World("health_aware.yaml"), o)))
          EXPECT_TRUE(e.kind != "health" && e.kind != "mission")
              << law << " outer adaptive " << outer << " seed " << seed << ": " << e.vehicle << " " << e.detail;
      }
}

// And with the failure, the baseline inner loop (whose estimate is 1) is
// found degraded by its tracking error, within 2 s, and retired.
TEST(HealthMonitor, TheTrackingErrorFindsABaselineVehicleThatLostARotor) {
  const std::vector<Event> events =
      Fly(LoadScenario(World("health_aware.yaml"), {"vehicles.0.controller.type=baseline"}));
  double failure = NAN;
  std::vector<Event> health, mission;
  for (const Event& e : events) {
    if (e.kind == "failure") failure = e.t_s;
    if (e.kind == "health") health.push_back(e);
    if (e.kind == "mission") mission.push_back(e);
  }
  ASSERT_FALSE(std::isnan(failure));
  ASSERT_GE(health.size(), 1u);
  EXPECT_EQ(health[0].vehicle, "q1");
  EXPECT_EQ(health[0].detail.rfind("degraded: tracking error", 0), 0u) << health[0].detail;
  EXPECT_NE(health[0].detail.find("lambda_hat 1.0000"), std::string::npos) << health[0].detail;
  EXPECT_GT(health[0].t_s, failure + 0.5);
  EXPECT_LT(health[0].t_s, failure + 2.0);
  ASSERT_GE(mission.size(), 1u);
  EXPECT_EQ(mission[0].vehicle, "q1");
  EXPECT_EQ(mission[0].detail.rfind("retire:", 0), 0u);
  for (const Event& e : health) EXPECT_EQ(e.vehicle, "q1") << e.detail;  // no other vehicle decided
}

}  // namespace
}  // namespace raven::worlds
