// The compiled world in closed loop: determinism, hover, crashes, separations.
#include "worlds/sim/simulation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace raven::worlds {
namespace {

const char* kTwo = R"(
duration: 3
noise: {position: 0.002, attitude: 0.002}
obstacles:
  - {type: pillar, position: [0, 0, 0], radius: 0.15, height: 3}
vehicles:
  - {name: a, position: [1.5, 0, 1], controller: {target: [1.2, 0.3, 1.2]}}
  - {name: b, position: [-1.5, 0, 1.5]}
)";

std::string HashAfter(const WorldSpec& w, int steps) {
  Simulation sim(w);
  for (int k = 0; k < steps; ++k) sim.step();
  return sim.state_hash();
}

TEST(Simulation, SameScenarioAndSeedHashIdentically) {
  const WorldSpec w = ParseScenario(kTwo, "two.yaml");
  EXPECT_EQ(HashAfter(w, 2000), HashAfter(w, 2000));
  WorldSpec other = w;
  other.seed = 2;  // different noise draws: a different trajectory
  EXPECT_NE(HashAfter(w, 2000), HashAfter(other, 2000));
}

TEST(Simulation, HoverLoopHoldsAndReachesItsTarget) {
  Simulation sim(ParseScenario(kTwo, "two.yaml", {"noise.position=0", "noise.attitude=0", "duration=8"}));
  const RunSummary s = sim.run();
  EXPECT_NEAR((sim.vehicle_state(0).p_WB - Eigen::Vector3d(1.2, 0.3, 1.2)).norm(), 0.0, 0.01);
  EXPECT_NEAR((sim.vehicle_state(1).p_WB - Eigen::Vector3d(-1.5, 0, 1.5)).norm(), 0.0, 1e-6);
  EXPECT_FALSE(s.vehicles[0].crashed);
  EXPECT_EQ(s.steps, 8000);
}

TEST(Simulation, MinimumSeparationsComeFromFcl) {
  Simulation sim(ParseScenario(kTwo, "two.yaml", {"noise.position=0", "noise.attitude=0", "duration=0.1"}));
  const RunSummary s = sim.run();
  // b hovers still at (-1.5, 0, 1.5): nearest is the pillar, 1.5 - 0.15 - 0.37 m away.
  const double half_span = vehicles::QuadrotorParams{}.half_span_m();
  EXPECT_NEAR(s.vehicles[1].min_separation_m, 1.5 - 0.15 - half_span, 1e-6);
  EXPECT_EQ(s.vehicles[1].nearest_object, "pillar0");
  EXPECT_NEAR(s.vehicles[1].min_vehicle_separation_m, 3.0 - 2 * half_span, 0.05);
}

TEST(Simulation, FallingVehicleCrashesAsAnEventNotAnAbort) {
  // Total collective loss of 90%: the vehicle falls from 2 m and hits the floor.
  Simulation sim(
      ParseScenario("duration: 3\nvehicles:\n  - position: [0, 0, 2]\nfailures:\n"
                    "  - {rotor: all, lambda: 0.1, time: 0.5}\n",
                    "fall.yaml"));
  const RunSummary s = sim.run();
  ASSERT_TRUE(s.vehicles[0].crashed);
  ASSERT_EQ(s.events.size(), 3u);
  EXPECT_EQ(s.events[0].kind, "failure");
  EXPECT_EQ(s.events[1].kind, "crash");
  EXPECT_NE(s.events[1].detail.find("floor"), std::string::npos) << s.events[1].detail;
  // A crash is down, at the crash.
  EXPECT_EQ(s.events[2].kind, "down");
  EXPECT_EQ(s.events[2].detail.rfind("crashed: hit", 0), 0u) << s.events[2].detail;
  EXPECT_TRUE(s.vehicles[0].down);
  EXPECT_EQ(s.vehicles[0].down_time_s, s.vehicles[0].crash_time_s);
  EXPECT_GT(s.vehicles[0].crash_time_s, 0.5);
  EXPECT_EQ(s.steps, 3000);                       // the run went on to its end
  EXPECT_LT(sim.vehicle_state(0).p_WB.z(), 0.1);  // lying on the floor, not through it
  EXPECT_GT(sim.vehicle_state(0).p_WB.z(), 0.0);
}

TEST(Simulation, GentleLandingIsNotACrash) {
  Simulation sim(ParseScenario("duration: 6\nvehicles:\n  - {position: [0, 0, 1], controller: {target: [0, 0, 0.0]}}\n",
                               "land.yaml"));
  const RunSummary s = sim.run();
  EXPECT_FALSE(s.vehicles[0].crashed);
  EXPECT_LT(sim.vehicle_state(0).p_WB.z(), 0.06);
}

// Hover at 1 m, then the motors cut to 5% at 1 s. crash.speed is raised so
// that the fall to the floor is a contact slower than the crash speed: the
// vehicle comes down without crashing and rests there, commanded at 1 m.
const char* kMotorsCut =
    "duration: 6\ncrash: {speed: 8}\nvehicles:\n  - position: [0, 0, 1]\nfailures:\n"
    "  - {rotor: all, lambda: 0.05, time: 1}\n";

TEST(Simulation, VehicleWhoseMotorsAreCutIsDownAfterTheFailureThoughItDidNotCrash) {
  Simulation sim(ParseScenario(kMotorsCut, "cut.yaml"));
  const RunSummary s = sim.run();
  const VehicleMetrics& v = s.vehicles[0];
  EXPECT_FALSE(v.crashed);
  ASSERT_TRUE(v.down);
  EXPECT_TRUE(sim.down(0));
  // It falls for about 0.45 s, then the rest begins; down_time is its start.
  EXPECT_GT(v.down_time_s, 1.0);
  EXPECT_LT(v.down_time_s, 2.0);
  const nlohmann::json j = s.to_json();
  EXPECT_EQ(j["vehicles"][0]["down"], true);
  EXPECT_EQ(j["vehicles"][0]["crashed"], false);
  EXPECT_DOUBLE_EQ(j["vehicles"][0]["down_time_s"].get<double>(), v.down_time_s);
  int downs = 0;
  for (const Event& e : s.events) {
    if (e.kind != "down") continue;
    ++downs;
    EXPECT_DOUBLE_EQ(e.t_s, v.down_time_s);
    EXPECT_EQ(e.detail.rfind("resting on the floor at z = ", 0), 0u) << e.detail;
  }
  EXPECT_EQ(downs, 1);
  // The events stay in time order: the failure, then the down.
  for (size_t k = 1; k < s.events.size(); ++k) EXPECT_LE(s.events[k - 1].t_s, s.events[k].t_s);
  // The time series: down is 0 until the rest is confirmed, then 1.
  const std::vector<std::string> cols = sim.log_columns();
  const auto at = std::find(cols.begin(), cols.end(), "q1.down");
  ASSERT_NE(at, cols.end());
  EXPECT_EQ(*(at - 1), "q1.crashed");
  EXPECT_EQ(sim.log_row()[at - cols.begin()], 1.0);
}

TEST(Simulation, VehicleOnTheFloorWaitingForItsClimbIsNotDown) {
  // On the floor (box bottom at 0) with its command there for 3 s, then a climb to 1 m.
  Simulation sim(
      ParseScenario("duration: 6\nvehicles:\n  - position: [0, 0, 0.04]\n    controller:\n"
                    "      target: [0, 0, 0.04]\n      commands:\n        - {time: 3, position: [0, 0, 1]}\n",
                    "wait.yaml"));
  const RunSummary s = sim.run();
  EXPECT_FALSE(s.vehicles[0].down);
  EXPECT_FALSE(s.vehicles[0].crashed);
  EXPECT_GT(sim.vehicle_state(0).p_WB.z(), 0.8);  // it did climb
  for (const Event& e : s.events) EXPECT_NE(e.kind, "down") << e.detail;
}

TEST(Simulation, AfterFailureFiguresAreAbsentForADownVehicleAndPresentForOneThatRecovers) {
  Simulation cut(ParseScenario(kMotorsCut, "cut.yaml"));
  const RunSummary down = cut.run();
  const FlightMetrics& f = down.vehicles[0].flight;
  ASSERT_TRUE(down.vehicles[0].down);
  EXPECT_NEAR(f.failure_time_s, 1.0, 0.011);
  for (double x : {f.max_roll_after_deg, f.max_pitch_after_deg, f.departure_radius_m, f.return_time_s,
                   f.altitude_drop_m, f.error_transient, f.error_after, f.power_10hz})
    EXPECT_TRUE(std::isnan(x)) << x;
  EXPECT_TRUE(std::isfinite(f.error_before));  // before the failure it flew: that figure stays
  EXPECT_EQ(f.absent_reason.rfind("vehicle down at ", 0), 0u) << f.absent_reason;
  const nlohmann::json j = ToJson(f);
  EXPECT_TRUE(j["departure_radius_m"].is_null());
  EXPECT_TRUE(j["altitude_drop_m"].is_null());
  EXPECT_EQ(j["absent_reason"], f.absent_reason);

  // A 20% collective loss the hover loop carries: every figure is there.
  Simulation mild(ParseScenario(kMotorsCut, "cut.yaml", {"failures.0.lambda=0.8"}));
  const RunSummary up = mild.run();
  const FlightMetrics& g = up.vehicles[0].flight;
  EXPECT_FALSE(up.vehicles[0].down);
  for (double x : {g.max_roll_after_deg, g.max_pitch_after_deg, g.departure_radius_m, g.altitude_drop_m, g.error_before,
                   g.error_transient})
    EXPECT_TRUE(std::isfinite(x)) << x;
  EXPECT_TRUE(g.absent_reason.empty()) << g.absent_reason;
  EXPECT_TRUE(ToJson(g)["absent_reason"].is_null());
}

TEST(Simulation, DelayShiftsTheMotorCommandsByExactlyTheDelay) {
  // With a 40 ms delay the first 40 physics steps still apply the initial hover thrust.
  const char* y = "duration: 1\ndelay: 0.04\nvehicles:\n  - {position: [0, 0, 1], controller: {target: [0, 0, 2]}}\n";
  Simulation delayed(ParseScenario(y, "d.yaml"));
  Simulation prompt(ParseScenario(y, "d.yaml", {"delay=0"}));
  const double hover = vehicles::QuadrotorParams{}.mass_kg * 9.81 / 4;
  for (int k = 0; k < 40; ++k) {
    delayed.step();
    prompt.step();
    ASSERT_NEAR(delayed.rotor_state(0).thrust_N[0], hover, 1e-12) << k;
  }
  EXPECT_GT(prompt.rotor_state(0).thrust_N[0], hover + 1e-3);
  delayed.step();
  EXPECT_GT(delayed.rotor_state(0).thrust_N[0], hover + 1e-6);
}

TEST(Simulation, HoverWithFlightTestDelayAndNoiseStaysCalm) {
  // 40 ms loop delay and motion-capture noise: the PD stand-in must not limit-cycle.
  Simulation sim(
      ParseScenario("duration: 5\ndelay: 0.04\nnoise: {position: 0.001, attitude: 0.002}\n"
                    "vehicles:\n  - position: [0, 0, 1]\n",
                    "calm.yaml"));
  double max_rate = 0.0, max_dev = 0.0;
  for (int k = 0; k < 5000; ++k) {
    sim.step();
    max_rate = std::max(max_rate, sim.vehicle_state(0).w_WB_W.norm());
    max_dev = std::max(max_dev, (sim.vehicle_state(0).p_WB - Eigen::Vector3d(0, 0, 1)).norm());
  }
  EXPECT_LT(max_rate, 0.2);
  EXPECT_LT(max_dev, 0.02);
}

// The room has walls but no ceiling: a vehicle that climbs above room.size z
// (or passes where a wall is not) has left the room, one event per vehicle,
// in summary.json; a flight that stays inside records nothing new.
TEST(Simulation, AVehicleAboveTheCeilingOrPastAMissingWallHasLeftTheRoom) {
  Simulation up(
      ParseScenario("duration: 4\nroom: {size: [8, 8, 2]}\nvehicles:\n  - position: [0, 0, 1]\n"
                    "    controller: {target: [0, 0, 2.6]}\n",
                    "ceiling.yaml"));
  const RunSummary s = up.run();
  ASSERT_TRUE(s.vehicles[0].left_room);
  EXPECT_GT(s.vehicles[0].left_room_time_s, 0.0);
  int left = 0;
  for (const Event& e : s.events)
    if (e.kind == "left_room") {
      ++left;
      EXPECT_EQ(e.detail.rfind("left the room above the ceiling at [", 0), 0u) << e.detail;
      EXPECT_EQ(e.t_s, s.vehicles[0].left_room_time_s);
    }
  EXPECT_EQ(left, 1);
  const nlohmann::json j = s.to_json();
  EXPECT_EQ(j["vehicles"][0]["left_room"], true);
  EXPECT_EQ(j["vehicles"][0]["left_room_time_s"].get<double>(), s.vehicles[0].left_room_time_s);

  Simulation out(
      ParseScenario("duration: 5\nroom: {size: [4, 4, 4], walls: false}\nvehicles:\n  - position: [0, 0, 1]\n"
                    "    controller: {target: [2.8, 0, 1]}\n",
                    "nowalls.yaml"));
  const RunSummary o = out.run();
  ASSERT_TRUE(o.vehicles[0].left_room);
  bool past = false;
  for (const Event& e : o.events)
    past = past || (e.kind == "left_room" && e.detail.find("past a wall") != std::string::npos);
  EXPECT_TRUE(past);

  Simulation stay(ParseScenario("duration: 2\nvehicles:\n  - position: [0, 0, 1]\n", "stay.yaml"));
  const RunSummary k = stay.run();
  EXPECT_FALSE(k.vehicles[0].left_room);
  for (const Event& e : k.events) EXPECT_NE(e.kind, "left_room");
  EXPECT_EQ(k.to_json()["vehicles"][0]["left_room_time_s"], nullptr);
}

}  // namespace
}  // namespace raven::worlds
