// The fault-tolerant inner loop (controller type ftc, vehicles/ftc.h) on the
// draganflyer at T/W 2.5 with aero on and rotor 1 lost completely in hover:
// it takes over at the failure, settles into the relaxed hover the solver
// computes (vehicles/relaxed_hover.h), holds position and altitude, and
// lands when told to (reported landed, not down); the baseline, MRAC and
// CMRAC in the same world come down. Flown without a loop delay: with the
// flight tests' 40 ms the vehicle is lost in the transient (vehicles/FTC.md).
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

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

// Flies to 25 s, and over the hold (from 4 s after the failure, the
// transient's end, vehicles/FTC.md, until the landing starts 12 s after it)
// the mean body rate and the largest horizontal and height offsets.
struct Hold {
  Eigen::Vector3d w_mean = Eigen::Vector3d::Zero();
  double worst_xy = 0, worst_z = 0;
  int samples = 0;
};
Hold FlyHold(Simulation& sim) {
  Hold h;
  while (sim.time_s() < 25.0 - 1e-9 && !sim.fault()) {
    sim.step();
    const double t = sim.time_s();
    if (t < 6.0 || t > 14.0) continue;
    const engine::BodyState s = sim.vehicle_state(0);
    h.w_mean += s.w_WB_B();
    ++h.samples;
    h.worst_xy = std::max(h.worst_xy, s.p_WB.head<2>().norm());
    h.worst_z = std::max(h.worst_z, std::abs(s.p_WB.z() - 1.0));
  }
  if (h.samples > 0) h.w_mean /= h.samples;
  return h;
}

TEST(Ftc, FliesTheRelaxedHoverHoldsPositionAndLands) {
  const WorldSpec spec = ParseScenario(World("{type: ftc, ftc: {land_after: 12}}"), "ftc.yaml");
  Simulation sim(spec);
  const vehicles::RotorSetModel m = vehicles::RotorSetModel::FromParams(spec.vehicles[0].params, 9.81);
  const vehicles::AeroCoefficients c = vehicles::ResolveAero(spec.air.aero, spec.vehicles[0].params, 9.81);
  const vehicles::RelaxedHover h = vehicles::SolveRelaxedHover(m, &c, {true, false, false, false}, 0.0);
  ASSERT_TRUE(h.feasible) << h.why;
  const Hold hold = FlyHold(sim);
  ASSERT_FALSE(sim.fault());
  ASSERT_GT(hold.samples, 0);
  const Eigen::Vector3d w = hold.w_mean;
  const double worst_xy = hold.worst_xy, worst_z = hold.worst_z;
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

// takeover: estimate. The loop is told nothing of the failure: its own
// per-rotor effectiveness estimate (vehicles/ftc.h, FtcDetector) decides.
struct Takeover {
  double t_s = -1;            // the ftc event's time, -1: none
  std::string detail;         // its text
  double min_lambda_hat = 1;  // the least per-rotor estimate over the flight before it
  int worst_rotor = -1;       // whose
  bool down = false;
};

Takeover FlyEstimate(WorldSpec spec, double until_s) {
  Simulation sim(spec);
  Takeover r;
  while (sim.time_s() < until_s - 1e-9 && !sim.fault()) {
    sim.step();
    const vehicles::InnerLoopState* s = sim.inner_state(0);
    if (s && !s->ftc_model)
      for (int i = 0; i < 4; ++i)
        if (s->ftc_detect.lambda_hat[i] < r.min_lambda_hat)
          r.min_lambda_hat = s->ftc_detect.lambda_hat[i], r.worst_rotor = i;
  }
  EXPECT_FALSE(sim.fault());
  for (const Event& e : sim.events())
    if (e.kind == "ftc" && r.t_s < 0) r.t_s = e.t_s, r.detail = e.detail;
  r.down = sim.down(0);
  return r;
}

// A complete loss in hover at T/W 2.5 (aero on, no delay): the residual is a
// whole rotor's thrust at the first sample that sees it, so the detector
// decides at the first controller sample after the failure (at t = 2 s the
// failure acts after that step's sample: 2.01 s). The bound is that sample;
// vehicles/FTC.md measures that one sample later already costs the
// relaxed hover's transient (1.74 m, down to 0.29 m). The rotor is named,
// and the loop then flies as the known takeover does (the same hold).
TEST(Ftc, TheEstimateDetectsACompleteLossAtTheFirstSampleAndFliesOn) {
  const WorldSpec spec =
      ParseScenario(World("{type: ftc, ftc: {takeover: estimate, land_after: 12}}"), "estimate.yaml");
  const double dT = 1.0 / spec.rates.controller_hz;
  Simulation sim(spec);
  const Hold hold = FlyHold(sim);
  const double worst_xy = hold.worst_xy, worst_z = hold.worst_z;
  ASSERT_FALSE(sim.fault());
  double t_ftc = -1, t_fail = -1;
  std::string detail;
  for (const Event& e : sim.events()) {
    if (e.kind == "failure") t_fail = e.t_s;
    if (e.kind == "ftc" && t_ftc < 0) t_ftc = e.t_s, detail = e.detail;
  }
  ASSERT_GE(t_fail, 0);
  ASSERT_GE(t_ftc, 0) << "no takeover";
  std::printf("complete loss: detected %.3f s after the failure (%s)\n", t_ftc - t_fail, detail.c_str());
  EXPECT_GT(t_ftc, t_fail);  // from the measurements, not from the failure
  EXPECT_LE(t_ftc - t_fail, dT + 1e-9);
  EXPECT_EQ(detail.find("relaxed hover"), 0u) << detail;
  EXPECT_NE(detail.find("rotor 1 estimated lost"), std::string::npos) << detail;
  EXPECT_LT(worst_xy, 0.5);
  EXPECT_LT(worst_z, 0.3);
  EXPECT_FALSE(sim.down(0));
}

// Each rotor, lost alone, is the one named (the residual's direction: the
// neighbours' moment arms are orthogonal to it, the opposite rotor's is
// against it).
TEST(Ftc, TheEstimateNamesTheLostRotor) {
  for (int rotor = 1; rotor <= 4; ++rotor) {
    std::string w = World("{type: ftc, ftc: {takeover: estimate}}");
    w.replace(w.find("rotor: 1"), 8, "rotor: " + std::to_string(rotor));
    const Takeover r = FlyEstimate(ParseScenario(w, "estimate.yaml"), 2.1);
    EXPECT_NE(r.detail.find("rotor " + std::to_string(rotor) + " estimated lost"), std::string::npos)
        << rotor << ": " << r.detail;
  }
}

// No failure: a hover with steps in position, altitude and heading, with
// the world's noise. The least per-rotor estimate stays far above 1/(T/W)
// (printed: the margin), and there is no takeover.
TEST(Ftc, TheEstimateDoesNotTakeOverAHealthyFlight) {
  std::string w = World(
      "{type: ftc, ftc: {takeover: estimate}, commands: [{time: 3, position: [1, 0, 1.5]}, "
      "{time: 7, position: [1, 1, 1], yaw: 1.5}, {time: 11, position: [0, 0, 1], yaw: -1}]}");
  w.replace(w.find("failures:"), std::string::npos, "");
  const Takeover r = FlyEstimate(ParseScenario(w, "healthy.yaml"), 16.0);
  std::printf("healthy hover and steps: least lambda_hat %.3f (rotor %d), threshold %.2f\n", r.min_lambda_hat,
              r.worst_rotor + 1, 1 / 2.5);
  EXPECT_LT(r.t_s, 0) << r.detail;
  EXPECT_GT(r.min_lambda_hat, 1 / 2.5);
  EXPECT_FALSE(r.down);
}

// The circle mission (four vehicles on the 0.6 m/s circle, prop-wash on,
// at the T/W 2.5 of vehicles/FTC.md's sweep, where the threshold is
// highest), every vehicle on ftc with the estimate and no failure: no takeover.
TEST(Ftc, TheEstimateDoesNotTakeOverTheCircleMission) {
  std::ifstream in(std::string(RAVEN_SOURCE_ROOT) + "/worlds/circle_pillar.yaml");
  std::stringstream text;
  text << in.rdbuf();
  WorldSpec spec = ParseScenario(text.str(), "circle_pillar.yaml",
                                 {"aero.enabled=true", "vehicles.0.thrust_to_weight=2.5",
                                  "vehicles.0.controller.type=ftc", "vehicles.0.controller.ftc.takeover=estimate"});
  spec.failures.clear();
  ASSERT_EQ(spec.vehicles.size(), 4u);
  for (const VehicleSpec& v : spec.vehicles) ASSERT_EQ(v.controller.inner.ftc.takeover, "estimate");
  Simulation sim(spec);
  double least = 1;
  while (sim.time_s() < 20.0 - 1e-9 && !sim.fault()) {
    sim.step();
    for (size_t i = 0; i < spec.vehicles.size(); ++i)
      least = std::min(least, sim.inner_state(static_cast<int>(i))->ftc_detect.lambda_hat.minCoeff());
  }
  ASSERT_FALSE(sim.fault());
  std::printf("circle mission: least lambda_hat %.3f, threshold %.2f\n", least,
              1 / spec.vehicles[0].params.thrust_to_weight);
  for (const Event& e : sim.events()) EXPECT_NE(e.kind, "ftc") << e.vehicle << " " << e.detail;
  EXPECT_GT(least, 1 / spec.vehicles[0].params.thrust_to_weight);
}

// A 75% loss at T/W 5.5, which the baseline flies holding its heading
// (lambda 0.25 >= 1/(T/W) 0.18): no takeover. At T/W 2.5 the same loss
// leaves the rotor under 1/(T/W) 0.4, where the heading cannot be held:
// there the estimate takes over at the first sample, as the known takeover
// does (vehicles/FTC.md: the baseline flies that world spinning).
TEST(Ftc, TheEstimateLeavesAPartialLossTheBeforeLawHoldsAndTakesOverOneItCannot) {
  std::string w = World("{type: ftc, ftc: {takeover: estimate}}");
  w.replace(w.find("loss: 1"), 7, "loss: 0.75");
  std::string strong = w;
  strong.replace(strong.find("thrust_to_weight: 2.5"), 21, "thrust_to_weight: 5.5");
  const Takeover held = FlyEstimate(ParseScenario(strong, "partial.yaml"), 12.0);
  std::printf("75%% at T/W 5.5: least lambda_hat %.3f (rotor %d), threshold %.3f\n", held.min_lambda_hat,
              held.worst_rotor + 1, 1 / 5.5);
  EXPECT_LT(held.t_s, 0) << held.detail;
  EXPECT_FALSE(held.down);
  const Takeover weak = FlyEstimate(ParseScenario(w, "partial.yaml"), 3.0);
  EXPECT_GT(weak.t_s, 2.0);
  EXPECT_LE(weak.t_s, 2.01 + 1e-9);
  EXPECT_NE(weak.detail.find("rotor 1 estimated lost"), std::string::npos) << weak.detail;
}

// The predictor (vehicles/ftc.h): with a 20 ms loop delay (the largest the
// law flies, vehicles/FTC.md) and no noise, the state predicted one delay
// ahead against the state measured one delay later. Over the hold (from 4
// s after the failure) it is that state to within a tenth of the state's
// own size (the closed loop settles about (-0.26, 0.46, 0.05, -0.06), off
// the relaxed hover). It is not better than taking the state now for the
// state then, in the hold nor in the transient: printed, and
// vehicles/FTC.md says why ("Loop delay").
TEST(Ftc, ThePredictedStateIsTheStateOneDelayLater) {
  std::string w = World("{type: ftc}");
  w.replace(w.find("delay: 0"), 8, "delay: 0.02");
  const std::string noise = "noise: {position: 0.001, attitude: 0.002}";
  w.replace(w.find(noise), noise.size(), "noise: {position: 0, attitude: 0}");
  const WorldSpec spec = ParseScenario(w, "predictor.yaml");
  Simulation sim(spec);
  const int p = 2;  // 20 ms at 100 Hz
  std::vector<Eigen::Vector4d> pred, meas;
  std::vector<double> when;
  long last_k = -1;
  while (sim.time_s() < 12.0 - 1e-9 && !sim.fault()) {
    sim.step();
    const vehicles::InnerLoopState* s = sim.inner_state(0);
    if (!s->ftc_model || s->ftc.k == last_k) continue;
    last_k = s->ftc.k;
    pred.push_back(s->ftc.s_pred);
    meas.push_back(s->ftc.s_meas);
    when.push_back(sim.time_s());
  }
  ASSERT_FALSE(sim.fault());
  ASSERT_EQ(sim.inner_model(0)->delay_s, 0.02);
  ASSERT_GT(pred.size(), 800u);
  double err_hold = 0, move_hold = 0, err_tr = 0, move_tr = 0, size_hold = 1e300;
  for (size_t i = 0; i + p < pred.size(); ++i) {
    const double e = (pred[i] - meas[i + p]).norm(), mv = (meas[i] - meas[i + p]).norm();
    if (when[i] >= 6.0)
      err_hold = std::max(err_hold, e), move_hold = std::max(move_hold, mv),
      size_hold = std::min(size_hold, meas[i + p].norm());
    if (when[i] < 3.0) err_tr = std::max(err_tr, e), move_tr = std::max(move_tr, mv);
  }
  std::printf(
      "predictor, 20 ms: largest error %.4f against the state's own change %.4f over the hold; %.3f against %.3f "
      "in the transient\n",
      err_hold, move_hold, err_tr, move_tr);
  EXPECT_LT(err_hold, 0.1 * size_hold);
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
      ParseScenario(World("{type: ftc, ftc: {before: mrac, takeover: estimate, land_after: 7, land_rate: 0.3, "
                          "reserve: 0.2}}"),
                    "ftc.yaml");
  const WorldSpec again = ParseScenario(ResolvedScenarioYaml(spec), "resolved.yaml");
  const vehicles::FtcConfig& f = again.vehicles[0].controller.inner.ftc;
  EXPECT_EQ(again.vehicles[0].controller.type, "ftc");
  EXPECT_EQ(f.before, "mrac");
  EXPECT_EQ(f.takeover, "estimate");
  EXPECT_EQ(f.land_after_s, 7.0);
  EXPECT_EQ(f.land_rate_mps, 0.3);
  EXPECT_EQ(f.reserve, 0.2);
}

TEST(Ftc, BadFtcSectionsAreRefused) {
  EXPECT_THROW(ParseScenario(World("{type: mrac, ftc: {land_after: 3}}"), "bad.yaml"), ScenarioError);
  EXPECT_THROW(ParseScenario(World("{type: ftc, ftc: {before: ftc}}"), "bad.yaml"), ScenarioError);
  EXPECT_THROW(ParseScenario(World("{type: ftc, ftc: {land_rate: -1}}"), "bad.yaml"), ScenarioError);
  EXPECT_THROW(ParseScenario(World("{type: ftc, ftc: {speed: 1}}"), "bad.yaml"), ScenarioError);
  EXPECT_THROW(ParseScenario(World("{type: ftc, ftc: {takeover: lambda}}"), "bad.yaml"), ScenarioError);
}

}  // namespace
}  // namespace raven::worlds
