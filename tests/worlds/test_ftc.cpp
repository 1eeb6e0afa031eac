// The fault-tolerant inner loop (controller type ftc, vehicles/ftc.h) on the
// draganflyer at T/W 2.5 with aero on and rotor 1 lost completely in hover:
// it takes over at the failure, settles into the relaxed hover the solver
// computes (vehicles/relaxed_hover.h), holds position and altitude, and
// lands when told to (reported landed, not down); the baseline, MRAC and
// CMRAC in the same world come down. Flown without a loop delay: with the
// flight tests' 40 ms the vehicle is lost in the transient (vehicles/FTC.md).
#include <string>

#include <gtest/gtest.h>

#include "vehicles/relaxed_hover.h"
#include "worlds/scenario/scenario.h"
#include "worlds/sim/simulation.h"

namespace raven::worlds {
namespace {

std::string World(const std::string& controller) {
  return R"(
duration: 25
delay: 0
noise: {position: 0.001, attitude: 0.002}
aero: {}
vehicles:
  - {thrust_to_weight: 2.5, position: [0, 0, 1], controller: )" +
         controller + R"(}
failures:
  - {vehicle: 0, rotor: 1, loss: 1, time: 2}
)";
}

TEST(Ftc, FliesTheRelaxedHoverHoldsPositionAndLands) {
  const WorldSpec spec = ParseScenario(World("{type: ftc, ftc: {land_after: 12}}"), "ftc.yaml");
  Simulation sim(spec);
  const vehicles::RotorSetModel m = vehicles::RotorSetModel::FromParams(spec.vehicles[0].params, 9.81);
  const vehicles::AeroCoefficients c = vehicles::ResolveAero(spec.air.aero, spec.vehicles[0].params, 9.81);
  const vehicles::RelaxedHover h = vehicles::SolveRelaxedHover(m, &c, {true, false, false, false}, 0.0);
  ASSERT_TRUE(h.feasible) << h.why;
  // The hold: from 4 s after the failure (the transient's, vehicles/FTC.md)
  // until the landing starts 12 s after it.
  Eigen::Vector3d w_sum = Eigen::Vector3d::Zero();
  int n = 0;
  double worst_xy = 0, worst_z = 0;
  while (sim.time_s() < 25.0 - 1e-9 && !sim.fault()) {
    sim.step();
    const double t = sim.time_s();
    if (t < 6.0 || t > 14.0) continue;
    const engine::BodyState s = sim.vehicle_state(0);
    w_sum += s.w_WB_B();
    ++n;
    worst_xy = std::max(worst_xy, s.p_WB.head<2>().norm());
    worst_z = std::max(worst_z, std::abs(s.p_WB.z() - 1.0));
  }
  ASSERT_FALSE(sim.fault());
  ASSERT_GT(n, 0);
  const Eigen::Vector3d w = w_sum / n;
  // The spin (rate and axis: the body-rate vector) within 10% of the solver's.
  EXPECT_NEAR(w.z() / h.w_B.z(), 1.0, 0.1) << w.transpose();
  EXPECT_LT((w - h.w_B).norm(), 0.1 * h.w_B.norm()) << w.transpose() << " vs " << h.w_B.transpose();
  EXPECT_LT(worst_xy, 0.5);
  EXPECT_LT(worst_z, 0.3);
  // Landed: on the floor, motors off, not down.
  EXPECT_FALSE(sim.down(0));
  EXPECT_LT(sim.vehicle_state(0).p_WB.z(), 0.1);
  EXPECT_LT(sim.rotor_state(0).thrust_N.maxCoeff(), 1e-3);
  bool took = false, landed = false;
  for (const Event& e : sim.events()) {
    took = took || (e.kind == "ftc" && e.detail.find("relaxed hover") == 0);
    landed = landed || e.kind == "landed";
    EXPECT_NE(e.kind, "crash") << e.detail;
  }
  EXPECT_TRUE(took);
  EXPECT_TRUE(landed);
}

TEST(Ftc, TheOtherLawsComeDownInTheSameWorld) {
  for (const char* law : {"baseline", "mrac", "cmrac"}) {
    const WorldSpec spec = ParseScenario(World(std::string("{type: ") + law + "}"), "other.yaml");
    Simulation sim(spec);
    const RunSummary s = sim.run({});
    EXPECT_FALSE(s.fault) << law;
    EXPECT_TRUE(sim.down(0)) << law;
  }
}

TEST(Ftc, WithoutAerodynamicsThereIsNoRelaxedHoverAndTheLawFliesOn) {
  std::string w = World("{type: ftc}");
  w.replace(w.find("aero: {}"), 8, "");
  Simulation sim(ParseScenario(w, "noaero.yaml"));
  while (sim.time_s() < 2.5) sim.step();
  bool said = false;
  for (const Event& e : sim.events())
    said = said || (e.kind == "ftc" && e.detail.find("no aerodynamics") != std::string::npos);
  EXPECT_TRUE(said);
}

TEST(Ftc, TheResolvedScenarioKeepsTheFtcSection) {
  const WorldSpec spec =
      ParseScenario(World("{type: ftc, ftc: {before: mrac, land_after: 7, land_rate: 0.3, reserve: 0.2}}"), "ftc.yaml");
  const WorldSpec again = ParseScenario(ResolvedScenarioYaml(spec), "resolved.yaml");
  const vehicles::FtcConfig& f = again.vehicles[0].controller.inner.ftc;
  EXPECT_EQ(again.vehicles[0].controller.type, "ftc");
  EXPECT_EQ(f.before, "mrac");
  EXPECT_EQ(f.land_after_s, 7.0);
  EXPECT_EQ(f.land_rate_mps, 0.3);
  EXPECT_EQ(f.reserve, 0.2);
}

TEST(Ftc, BadFtcSectionsAreRefused) {
  EXPECT_THROW(ParseScenario(World("{type: mrac, ftc: {land_after: 3}}"), "bad.yaml"), ScenarioError);
  EXPECT_THROW(ParseScenario(World("{type: ftc, ftc: {before: ftc}}"), "bad.yaml"), ScenarioError);
  EXPECT_THROW(ParseScenario(World("{type: ftc, ftc: {land_rate: -1}}"), "bad.yaml"), ScenarioError);
  EXPECT_THROW(ParseScenario(World("{type: ftc, ftc: {speed: 1}}"), "bad.yaml"), ScenarioError);
}

}  // namespace
}  // namespace raven::worlds
