// The compiled world in closed loop: determinism, hover, crashes, separations.
#include "worlds/sim/simulation.h"

#include <gtest/gtest.h>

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
  Simulation sim(ParseScenario("duration: 3\nvehicles:\n  - position: [0, 0, 2]\nfailures:\n"
                               "  - {rotor: all, lambda: 0.1, time: 0.5}\n",
                               "fall.yaml"));
  const RunSummary s = sim.run();
  ASSERT_TRUE(s.vehicles[0].crashed);
  ASSERT_EQ(s.events.size(), 2u);
  EXPECT_EQ(s.events[0].kind, "failure");
  EXPECT_EQ(s.events[1].kind, "crash");
  EXPECT_NE(s.events[1].detail.find("floor"), std::string::npos) << s.events[1].detail;
  EXPECT_GT(s.vehicles[0].crash_time_s, 0.5);
  EXPECT_EQ(s.steps, 3000);  // the run went on to its end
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
  Simulation sim(ParseScenario("duration: 5\ndelay: 0.04\nnoise: {position: 0.001, attitude: 0.002}\n"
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

}  // namespace
}  // namespace raven::worlds
