// The mission manager (key mission; formation/mission.h) and limited
// communication (key formation.communication; formation/communication.h) on
// flown missions: what each policy does to the formation, that a policy
// without a decision and all-to-all links fly today's mission bit for bit,
// and that the baseline outer loop needs nobody's messages.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "worlds/sim/simulation.h"

namespace raven::worlds {
namespace {

std::string World(const std::string& name) { return std::string(RAVEN_SOURCE_ROOT) + "/worlds/" + name; }

// The pillar mission, MRAC on every vehicle (its estimate decides q1's
// 75% loss 0.9 s after the failure), the given outer loop and overrides.
nlohmann::json Fly(std::vector<std::string> o, bool adaptive_outer = true) {
  o.push_back("vehicles.0.controller.type=mrac");
  o.push_back(std::string("formation.adaptive=") + (adaptive_outer ? "true" : "false"));
  Simulation sim(LoadScenario(World("circle_pillar.yaml"), o));
  const nlohmann::json j = sim.run(RunOptions{}).to_json();
  EXPECT_EQ(j["status"], "ok");
  return j;
}

std::vector<nlohmann::json> Events(const nlohmann::json& j, const std::string& kind) {
  std::vector<nlohmann::json> out;
  for (const auto& e : j["events"])
    if (e["kind"] == kind) out.push_back(e);
  return out;
}

// Counter-clockwise gap from phase a to phase b, in [0, 2 pi).
double Gap(double a, double b) {
  const double g = std::fmod(b - a, 2 * M_PI);
  return g < 0 ? g + 2 * M_PI : g;
}

TEST(MissionManager, APolicyThatDecidesNothingFliesTodaysMissionBitForBit) {
  const std::string plain = Fly({"failures=[]"})["state_hash"];
  for (const char* p : {"widen", "retire", "slow"}) {
    const nlohmann::json j = Fly({"failures=[]", std::string("mission.policy=") + p});
    EXPECT_EQ(j["state_hash"], plain) << p;
    EXPECT_TRUE(Events(j, "mission").empty()) << p;
    EXPECT_EQ(j["mission"]["policy"], p);
  }
}

TEST(MissionManager, RetireLandsTheDegradedVehicleOutsideTheCircleAndReSpacesTheOthers) {
  // 5 s longer than the world's run: time for the ramped way out and descent.
  const nlohmann::json j = Fly({"mission.policy=retire", "duration=35"});
  const auto health = Events(j, "health");
  const auto mission = Events(j, "mission");
  ASSERT_EQ(health.size(), 1u);
  EXPECT_EQ(health[0]["vehicle"], "q1");
  ASSERT_EQ(mission.size(), 2u);  // retire, then land
  EXPECT_EQ(mission[0]["vehicle"], "q1");
  EXPECT_EQ(mission[0]["detail"].get<std::string>().rfind("retire:", 0), 0u);
  EXPECT_EQ(mission[1]["detail"].get<std::string>().rfind("land:", 0), 0u);
  EXPECT_GE(mission[0]["t_s"].get<double>(), health[0]["t_s"].get<double>());
  ASSERT_EQ(j["mission"]["retired"].size(), 1u);
  // q1 on the floor at the landing point the event announces, at least
  // 1.5 m outside the 1.5 m circle (its command ramps to rest beyond where
  // it stopped), landed (not down: it was commanded there), and no vehicle
  // crashed or down.
  double lx = NAN, ly = NAN;
  ASSERT_EQ(std::sscanf(mission[1]["detail"].get<std::string>().c_str(), "land: going down at (%lf, %lf)", &lx, &ly),
            2);
  EXPECT_GE(std::hypot(lx, ly), 3.0 - 1e-2);
  const nlohmann::json& q1 = j["vehicles"][0];
  EXPECT_NEAR(q1["final_position_m"][0].get<double>(), lx, 0.1);
  EXPECT_NEAR(q1["final_position_m"][1].get<double>(), ly, 0.1);
  EXPECT_LT(q1["final_position_m"][2].get<double>(), 0.1);
  for (const auto& v : j["vehicles"]) {
    EXPECT_FALSE(v["down"].get<bool>()) << v["name"];
    EXPECT_FALSE(v["crashed"].get<bool>()) << v["name"];
  }
  // The other three on equal slots: 120 degrees apart at the end.
  std::vector<double> ph;
  for (int i = 1; i < 4; ++i) {
    const nlohmann::json& p = j["vehicles"][i]["final_position_m"];
    ph.push_back(std::atan2(p[1].get<double>(), p[0].get<double>()));
  }
  EXPECT_NEAR(Gap(ph[0], ph[1]), 2 * M_PI / 3, 0.08);
  EXPECT_NEAR(Gap(ph[1], ph[2]), 2 * M_PI / 3, 0.08);
  EXPECT_NEAR(Gap(ph[2], ph[0]), 2 * M_PI / 3, 0.08);
}

TEST(MissionManager, WidenOpensTheGapsBesideTheDegradedVehicle) {
  const nlohmann::json j = Fly({"mission.policy=widen", "mission.widen_gap=2"});
  ASSERT_EQ(Events(j, "mission").size(), 1u);
  std::vector<double> ph;
  for (int i = 0; i < 4; ++i) {
    const nlohmann::json& p = j["vehicles"][i]["final_position_m"];
    ph.push_back(std::atan2(p[1].get<double>(), p[0].get<double>()));
  }
  // Gaps q4-q1 and q1-q2 twice q2-q3 and q3-q4: 120, 120, 60, 60 degrees.
  EXPECT_NEAR(Gap(ph[3], ph[0]), 2 * M_PI / 3, 0.1);
  EXPECT_NEAR(Gap(ph[0], ph[1]), 2 * M_PI / 3, 0.1);
  EXPECT_NEAR(Gap(ph[1], ph[2]), M_PI / 3, 0.1);
  EXPECT_NEAR(Gap(ph[2], ph[3]), M_PI / 3, 0.1);
}

TEST(MissionManager, SlowHoldsTheFormationBackUntilTheDegradedVehicleTracks) {
  // The baseline outer loop (g = 0), so that the mission's clock is the
  // policy's alone: eta = t less the time lost at half speed.
  const nlohmann::json plain = Fly({}, false);
  const nlohmann::json j = Fly({"mission.policy=slow"}, false);
  const auto mission = Events(j, "mission");
  ASSERT_EQ(mission.size(), 2u);
  EXPECT_EQ(mission[0]["detail"].get<std::string>().rfind("slow:", 0), 0u);
  EXPECT_EQ(mission[1]["detail"].get<std::string>().rfind("resume:", 0), 0u);
  // Below full speed from the decision until the ramp back up after resume.
  const double waited = mission[1]["t_s"].get<double>() - mission[0]["t_s"].get<double>();
  const double ramp = 3.0;  // formation::MissionConfig::ramp_s, the default
  EXPECT_NEAR(j["mission"]["slowed_s"].get<double>(), waited + ramp, 0.02);
  // The two smoothsteps are symmetric, so the mission's clock loses what a
  // step to half speed for `waited` seconds loses: the formation ends
  // behind the plain mission's by omega waited / 2 (omega 0.4 rad/s):
  // compare q3's phase.
  auto phase = [](const nlohmann::json& s) {
    const nlohmann::json& p = s["vehicles"][2]["final_position_m"];
    return std::atan2(p[1].get<double>(), p[0].get<double>());
  };
  const double behind = std::remainder(phase(plain) - phase(j), 2 * M_PI);
  EXPECT_NEAR(behind, 0.4 * waited / 2, 0.05);
}

// The key as written selects the centralised law (formation::IsAllToAll):
// the same flight, bit for bit, and no communication block. That the
// per-vehicle law with all-to-all links is the centralised law bit for bit
// is CommAllToAll.IsTheCentralisedLawBitForBit (tests/formation).
TEST(Communication, AllToAllLinksFlyTodaysMissionBitForBit) {
  const std::string plain = Fly({})["state_hash"];
  const nlohmann::json j = Fly({"formation.communication=all"});
  EXPECT_EQ(j["state_hash"], plain);
  EXPECT_FALSE(j.contains("communication"));
  EXPECT_EQ(Fly({"formation.communication.graph=all", "formation.communication.delay=0"})["state_hash"], plain);
}

TEST(Communication, TheBaselineOuterLoopNeedsNobodysMessages) {
  const std::string plain = Fly({}, false)["state_hash"];
  const nlohmann::json j = Fly(
      {"formation.communication.graph=ring", "formation.communication.delay=0.1", "formation.communication.drop=0.5"},
      false);
  EXPECT_EQ(j["state_hash"], plain);
  EXPECT_GT(j["communication"]["messages_dropped"].get<double>(), 0.0);
}

TEST(Communication, ARingChangesTheAdaptiveLawAndTheSummarySaysWhatEachHeard) {
  const std::string plain = Fly({})["state_hash"];
  const nlohmann::json j = Fly({"formation.communication=ring"});
  EXPECT_NE(j["state_hash"], plain);
  ASSERT_TRUE(j.contains("communication"));
  EXPECT_EQ(j["communication"]["graph"], "ring");
  EXPECT_EQ(j["communication"]["messages_dropped"], 0);
  for (const auto& v : j["communication"]["vehicles"]) {
    EXPECT_DOUBLE_EQ(v["others_heard_mean"].get<double>(), 2.0) << v["name"];  // its two neighbours, always
    EXPECT_EQ(v["oldest_message_s"].get<double>(), 0.0);
  }
  // A range of 2.2 m on the 1.5 m circle: the neighbours (2.12 m apart) but
  // not the vehicle opposite (3 m).
  const nlohmann::json r = Fly({"formation.communication.range=2.2"});
  for (const auto& v : r["communication"]["vehicles"]) {
    EXPECT_GT(v["others_heard_mean"].get<double>(), 1.5) << v["name"];
    EXPECT_LT(v["others_heard_mean"].get<double>(), 2.5) << v["name"];
  }
}

}  // namespace
}  // namespace raven::worlds
