// The formation mission in the world: phase failures, prop-wash, collisions, errors.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "worlds/sim/simulation.h"

namespace raven::worlds {
namespace {

const char* kCircle = R"(
duration: 14
obstacles:
  - {type: pillar, name: pillar, position: [0, 0, 0], radius: 0.15, height: 3}
formation: {type: circle, vehicles: 3, radius: 1.5, height: 1.0, omega: 0.4, start: 1.0}
vehicles:
  - controller: {type: baseline}
failures:
  - {vehicle: q1, rotor: 3, lambda: 0.5, phase: 1.2}
)";

std::string ErrorOf(const std::string& yaml) {
  try {
    ParseScenario(yaml, "w.yaml");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

// In the flight-test world (section 6.4) with the adaptive
// outer loop, after q1's failure the vehicle trailing it (q3, a third of a
// lap behind) yields: its commanded waypoint moves clockwise for a while.
// Under the literal reading of (6.4) over e_form the bias is zero while one
// vehicle is off its slot, so its command only advances or stops, but for
// the small back-steps a second vehicle's offset gives. When q1 keeps its
// own slot (bias_self false, the default) q1 returns sooner and q3 yields
// for a shorter while than when every command moves with the bias
// (bias_self true, (6.12) read literally).
TEST(Swarm, TheVehicleTrailingAFailedOneYieldsUnderTheDefaultBias) {
  auto backward_rad = [](const std::string& bias, bool self) {
    Simulation sim(LoadScenario(std::string(RAVEN_SOURCE_ROOT) + "/worlds/default.yaml",
                                {"formation.adaptive=true", "formation.bias=" + bias, "duration=24",
                                 std::string("formation.bias_self=") + (self ? "true" : "false")}));
    double prev = NAN, backward = 0.0;
    while (sim.time_s() < 24.0 - 1e-9) {
      sim.step();
      const Eigen::Vector3d c = sim.command(2);
      const double ph = std::atan2(c.y(), c.x());
      if (!std::isnan(prev)) backward += std::max(0.0, -std::remainder(ph - prev, 2 * M_PI));
      prev = ph;
    }
    return backward;
  };
  const double yield = backward_rad("relative_offsets", false), every = backward_rad("relative_offsets", true);
  const double literal = backward_rad("formation_errors", false);
  EXPECT_GT(yield, 0.1);            // rad of clockwise travel of the command: 15 cm of arc or more
  EXPECT_GT(every, 0.3);            // about half a metre when q1's command moves with the others
  EXPECT_LT(literal, 0.5 * yield);  // the literal bias is zero for one vehicle off its slot; two off move it a little
}

TEST(Swarm, VehiclesStartOnTheirSlotsAndCircle) {
  Simulation sim(ParseScenario(kCircle, "c.yaml", {"failures=[]"}));
  ASSERT_EQ(sim.num_vehicles(), 3);
  for (int i = 0; i < 3; ++i) {
    const double th = 2 * M_PI * i / 3;
    EXPECT_NEAR((sim.vehicle_state(i).p_WB - Eigen::Vector3d(1.5 * std::cos(th), 1.5 * std::sin(th), 1.0)).norm(), 0,
                1e-12);
  }
  for (int k = 0; k < 6000; ++k) sim.step();
  // After 5 s of mission at up to 0.4 rad/s the first vehicle has moved
  // counter-clockwise with its command (the adaptive outer loop's eta slows
  // the formation while the vehicles lag it, so not the full 2 rad), on the circle.
  const Eigen::Vector3d p = sim.vehicle_state(0).p_WB;
  const Eigen::Vector3d c = sim.command(0);
  EXPECT_GT(std::atan2(c.y(), c.x()), 0.5);
  EXPECT_NEAR(std::atan2(p.y(), p.x()), std::atan2(c.y(), c.x()), 0.2);
  EXPECT_NEAR(p.head<2>().norm(), 1.5, 0.2);
}

// A vehicle on a moving slot is fed its velocity; without the slot's
// centripetal acceleration the loop makes the turning tilt from its errors
// and flies ahead of its command (the lead vehicles/INNER_LOOPS.md measures);
// fed forward, that tilt is the design state's equilibrium and most of the
// lead is gone.
TEST(Swarm, TheSlotsAccelerationFedForwardRemovesMostOfTheSteadyLead) {
  auto lead_rad = [](bool fed) {
    Simulation sim(
        ParseScenario(kCircle, "c.yaml",
                      {"failures=[]", "formation.adaptive=false", "dynamics=linear", "duration=12",
                       std::string("vehicles.0.controller.acceleration_feed_forward=") + (fed ? "true" : "false")}));
    double sum = 0.0;
    long n = 0;
    while (sim.time_s() < 12.0 - 1e-9) {
      sim.step();
      if (sim.time_s() < 8.0) continue;
      for (int i = 0; i < sim.num_vehicles(); ++i) {
        const Eigen::Vector3d p = sim.vehicle_state(i).p_WB, c = sim.command(i);
        sum += std::remainder(std::atan2(p.y(), p.x()) - std::atan2(c.y(), c.x()), 2 * M_PI);
        ++n;
      }
    }
    return sum / n;
  };
  const double without = lead_rad(false), with = lead_rad(true);
  EXPECT_GT(without, 0.01);  // rad ahead of the command, every vehicle
  EXPECT_LT(std::abs(with), 0.4 * without);
}

TEST(Swarm, FailureStartsWhenTheVehicleReachesThetaFail) {
  Simulation sim(ParseScenario(kCircle, "c.yaml"));
  const RunSummary s = sim.run();
  double t_fail = -1;
  for (const Event& e : s.events)
    if (e.kind == "failure") t_fail = e.t_s;
  ASSERT_GT(t_fail, 1.0);
  // Where was q1 then? Its phase crossed 1.2 rad at that moment (trace at 100 Hz).
  for (const TraceSample& ts : sim.trace(0)) {
    if (std::abs(ts.t - t_fail) < 0.005) {
      EXPECT_NEAR(std::atan2(ts.p.y(), ts.p.x()), 1.2, 0.02);
    }
    if (ts.t < t_fail - 0.01) {
      EXPECT_EQ(ts.lambda, Eigen::Vector4d::Ones());
    }
    if (ts.t > t_fail + 0.01) {
      EXPECT_EQ(ts.lambda[2], 0.5);
    }
  }
}

TEST(Swarm, PropWashPushesALowerVehicleDownOnlyWhenEnabled) {
  const char* stack =
      "duration: 3\nvehicles:\n  - {name: top, position: [0, 0, 2.0]}\n"
      "  - {name: low, position: [0, 0, 1.4]}\nrates: {controller: 100}\n";
  Simulation on(ParseScenario(stack, "s.yaml", {"propwash.enabled=true"}));
  Simulation off(ParseScenario(stack, "s.yaml", {"propwash.enabled=false"}));
  double min_on = 9, min_off = 9;
  for (int k = 0; k < 3000; ++k) {
    on.step();
    off.step();
    min_on = std::min(min_on, on.vehicle_state(1).p_WB.z());
    min_off = std::min(min_off, off.vehicle_state(1).p_WB.z());
  }
  EXPECT_LT(min_on, 1.4 - 0.02);   // the lower vehicle sinks in the wake
  EXPECT_GT(min_off, 1.4 - 1e-6);  // and holds without it
  EXPECT_LT(on.rotor_state(1).wake.maxCoeff(), 1.0);
  EXPECT_EQ(on.rotor_state(0).wake, Eigen::Vector4d::Ones());  // nothing above the top one
}

TEST(Swarm, OverlappingVehiclesGiveOneCollisionEventWithAClass) {
  // b flies into a and stays there, 0.3 m from its centre (contact dynamics
  // off, so they overlap). They may not start inside one another: the
  // scenario refuses that, so the overlap begins in flight.
  // a is the failed vehicle the classes are relative to; its failure (at the
  // end, and keeping all its thrust) changes no flight.
  Simulation sim(
      ParseScenario("duration: 4\ncollisions: {dynamics: false}\nvehicles:\n"
                    "  - {name: a, position: [0, 0, 1]}\n"
                    "  - {name: b, position: [1.2, 0, 1], controller: {type: hover_pd, target: [0.3, 0, 1]}}\n"
                    "failures:\n  - {vehicle: a, rotor: 1, lambda: 1, time: 4}\n",
                    "o.yaml"));
  const RunSummary s = sim.run();
  int n = 0;
  for (const Event& e : s.events)
    if (e.kind == "collision") ++n;
  EXPECT_EQ(n, 1);  // onset only, not every step
  EXPECT_EQ(s.swarm.enabled, false);
  EXPECT_LT(s.vehicles[0].min_vehicle_separation_m, 0.0);
}

TEST(Swarm, FailedVehicleOnTheFloorIsDownAndHasNoDepartureRadius) {
  // q1's motors cut to 5% at theta_fail; a fall slower than crash.speed: it rests on the floor.
  Simulation sim(ParseScenario(kCircle, "c.yaml",
                               {"duration=12", "crash.speed=8", "failures.0.rotor=all", "failures.0.lambda=0.05"}));
  const RunSummary s = sim.run();
  ASSERT_TRUE(std::isfinite(s.swarm.failure_time_s));
  EXPECT_TRUE(s.swarm.failed_vehicle_down);
  EXPECT_TRUE(s.vehicles[0].down);
  EXPECT_GT(s.swarm.failed_vehicle_down_time_s, s.swarm.failure_time_s);
  EXPECT_TRUE(std::isnan(s.swarm.departure_radius_m));
  EXPECT_EQ(s.swarm.departure_absent_reason.rfind("vehicle down at ", 0), 0u) << s.swarm.departure_absent_reason;
  const nlohmann::json j = s.to_json();
  EXPECT_TRUE(j["swarm"]["departure_radius_m"].is_null());
  EXPECT_EQ(j["swarm"]["failed_vehicle_down"], true);
  // The others fly on.
  EXPECT_FALSE(s.vehicles[1].down);
  EXPECT_FALSE(s.vehicles[2].down);
}

TEST(Swarm, BadFormationInputNamesTheField) {
  const std::string base = "obstacles:\n  - {type: pillar, position: [0, 0, 0], radius: 0.15, height: 3}\n";
  EXPECT_NE(ErrorOf(base + "formation: {vehicles: 1}\n").find("formation.vehicles: value 1 out of range"),
            std::string::npos)
      << ErrorOf(base + "formation: {vehicles: 1}\n");
  EXPECT_NE(ErrorOf(base + "formation: {radius: 0.3}\n")
                .find("formation.radius: radius 0.3 m puts the vehicles inside pillar"),
            std::string::npos);
  EXPECT_NE(ErrorOf(base + "formation: {alpha: 0}\n").find("formation.alpha: must be > 0"), std::string::npos);
  EXPECT_NE(ErrorOf(base + "formation: {}\nfailures:\n  - {vehicle: 0, rotor: 3, lambda: 0.5, phase: 4}\n")
                .find("failures.0.phase: value 4 out of range"),
            std::string::npos);
  EXPECT_NE(ErrorOf(base + "formation: {}\nfailures:\n  - {vehicle: q9, rotor: 3, lambda: 0.5, phase: 1}\n")
                .find("no vehicle 'q9'"),
            std::string::npos);
  EXPECT_NE(ErrorOf(base + "formation: {}\nfailures:\n  - {vehicle: 0, rotor: 7, lambda: 0.5, phase: 1}\n")
                .find("failures.0.rotor"),
            std::string::npos);
  EXPECT_NE(ErrorOf("vehicles: [{}]\nfailures:\n  - {lambda: 0.5, phase: 1}\n").find("needs a formation"),
            std::string::npos);
  EXPECT_EQ(ErrorOf(base + "formation: {alpha: 0}\n").rfind("w.yaml:3:", 0), 0u);
}

}  // namespace
}  // namespace raven::worlds
