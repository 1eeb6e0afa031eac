// `dynamics: bullet | nonlinear | linear` in the simulation: the
// same scenario under each, the floor for the models, the actuators'
// defaults, and the key's errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "tests/support/run_raven.h"
#include "worlds/sim/simulation.h"

namespace raven::worlds {
namespace {

using namespace raven::testing_cli;

// A small step of every output from hover: x, y, z and yaw.
const char* kSmallStep =
    "duration: 2.5\nvehicles:\n  - position: [0, 0, 1]\n    thrust_to_weight: 2.5\n"
    "    controller: {type: baseline, commands: [{time: 0.2, position: [0.1, -0.05, 1.05], yaw: 0.05}]}\n";

std::vector<Eigen::Vector4d> Path(const std::string& dynamics) {
  Simulation sim(ParseScenario(kSmallStep, "small.yaml", {"dynamics=" + dynamics}));
  sim.run();
  std::vector<Eigen::Vector4d> out;
  for (const TraceSample& s : sim.trace(0)) out.emplace_back(s.p.x(), s.p.y(), s.p.z(), s.rpy.z());
  return out;
}

// The largest gap between two paths in each output, over that output's
// largest excursion from its start under `ref`.
Eigen::Vector4d RelativeGap(const std::vector<Eigen::Vector4d>& ref, const std::vector<Eigen::Vector4d>& other) {
  Eigen::Vector4d gap = Eigen::Vector4d::Zero(), amp = Eigen::Vector4d::Zero();
  for (size_t k = 0; k < std::min(ref.size(), other.size()); ++k) {
    gap = gap.cwiseMax((ref[k] - other[k]).cwiseAbs());
    amp = amp.cwiseMax((ref[k] - ref[0]).cwiseAbs());
  }
  return gap.cwiseQuotient(amp);
}

// For small inputs about hover (3.1) is the rigid body: nonlinear and
// bullet agree within 1% over 2 s in every output; (3.2), without the motor
// lag and the rotors' torques, agrees to first order (within 5%).
TEST(DynamicsSim, SmallStepsAboutHoverAgreeUnderEveryDynamics) {
  const auto bullet = Path("bullet"), nonlinear = Path("nonlinear"), linear = Path("linear");
  ASSERT_GT(bullet.size(), 200u);
  const Eigen::Vector4d n = RelativeGap(bullet, nonlinear), l = RelativeGap(bullet, linear);
  for (int k = 0; k < 4; ++k) {
    EXPECT_LT(n[k], 0.01) << "output " << k;
    EXPECT_LT(l[k], 0.05) << "output " << k;
    EXPECT_GT(l[k], 0.0) << "output " << k;  // a different model, not the same path
  }
}

// The floor is the same for every dynamics: a vehicle that loses 90% of all
// its rotors falls, hits the floor, and is down.
TEST(DynamicsSim, AVehicleThatFallsToTheFloorIsDownUnderEveryDynamics) {
  for (const char* d : {"bullet", "nonlinear", "linear"}) {
    Simulation sim(
        ParseScenario("duration: 4\nvehicles:\n  - {position: [0, 0, 1.5], controller: {type: baseline}}\n"
                      "failures: [{vehicle: 0, rotor: all, lambda: 0.1, time: 0.5}]\n",
                      "fall.yaml", {std::string("dynamics=") + d}));
    const RunSummary s = sim.run();
    EXPECT_TRUE(s.vehicles[0].down) << d;
    EXPECT_TRUE(s.vehicles[0].crashed) << d;
    EXPECT_NEAR(sim.vehicle_state(0).p_WB.z(), 0.5 * sim.spec().vehicles[0].params.body_height_m, 0.03) << d;
    bool floor = false;
    for (const auto& e : s.events) floor = floor || (e.kind == "crash" && e.detail.find("floor") != std::string::npos);
    EXPECT_TRUE(floor) << d;
  }
}

// Under linear the actuators have no limits and no lag unless asked: the
// allocator passes a thrust above T_max through, and the motors make it at
// once. With actuators.saturation the limit is back.
TEST(DynamicsSim, LinearHasNoSaturationOrMotorLagUnlessAsked) {
  auto peak = [](const std::vector<std::string>& sets) {
    Simulation sim(
        ParseScenario("duration: 1\nvehicles:\n  - {position: [0, 0, 1], thrust_to_weight: 1.05,\n"
                      "     controller: {type: baseline, commands: [{time: 0.1, position: [0, 0, 3]}]}}\n",
                      "climb.yaml", sets));
    double peak_N = 0.0;
    for (int k = 0; k < 1000; ++k) {
      sim.step();
      peak_N = std::max(peak_N, sim.rotor_state(0).thrust_N.maxCoeff());
    }
    return peak_N;
  };
  const WorldSpec w = ParseScenario("vehicles:\n  - {thrust_to_weight: 1.05}\n", "w.yaml");
  const double Tmax = vehicles::RotorSetModel::FromParams(w.vehicles[0].params, w.physics.gravity_mps2).max_thrust_N;
  EXPECT_GT(peak({"dynamics=linear"}), 1.05 * Tmax);
  EXPECT_LE(peak({"dynamics=linear", "actuators.saturation=true"}), Tmax + 1e-12);
  EXPECT_LE(peak({"dynamics=bullet"}), Tmax + 1e-12);
  const std::string one = "vehicles:\n  - {position: [0, 0, 1]}\n";
  EXPECT_FALSE(ParseScenario("dynamics: linear\n" + one, "w.yaml").physics.actuators.motor_lag);
  EXPECT_TRUE(ParseScenario("dynamics: nonlinear\n" + one, "w.yaml").physics.actuators.motor_lag);
  EXPECT_TRUE(ParseScenario("dynamics: nonlinear\n" + one, "w.yaml").physics.actuators.saturation);
}

// (3.2) as written has no heading in its horizontal rows, and the loop
// then takes its errors in the world frame: under dynamics linear a step
// in x flown at a heading of 1.2 rad follows the world path of the same
// step at heading 0; at heading 0 the two frames are one. (In the
// heading's frame the loop turns with the measured heading, noise and all,
// so its path at 1.2 rad is the same only to within that noise. What the
// frames change is a heading that turns under a tilted vehicle: (3.2)
// keeps the tilt in the world frame, a rigid body turns it with itself;
// tests/vehicles/test_dynamics.cpp checks the model's rows.)
TEST(DynamicsSim, UnderLinearAsWrittenTheHeadingDoesNotEnterTheHorizontalMotion) {
  auto path = [](double yaw, const std::string& frame) {
    const std::string y = std::to_string(yaw);
    const std::string yaml = "duration: 3\ndynamics: linear\nlinear: {frame: " + frame +
                             "}\nvehicles:\n  - position: [0, 0, 1]\n    yaw: " + y +
                             "\n    controller: {type: baseline, yaw: " + y +
                             ", commands: [{time: 0.2, position: [0.5, 0, 1], yaw: " + y + "}]}\n";
    Simulation sim(ParseScenario(yaml, "turn.yaml"));
    sim.run();
    std::vector<Eigen::Vector3d> out;  // x, y, heading
    for (const TraceSample& s : sim.trace(0)) out.emplace_back(s.p.x(), s.p.y(), s.rpy.z());
    return out;
  };
  auto gap = [](const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b) {
    double g = 0.0;
    for (size_t k = 0; k < std::min(a.size(), b.size()); ++k) g = std::max(g, (a[k] - b[k]).head<2>().norm());
    return g;
  };
  const auto level = path(0.0, "world"), turned = path(1.2, "world");
  ASSERT_GT(level.size(), 200u);
  EXPECT_NEAR(turned.back().z(), 1.2, 1e-6);  // flown at that heading
  EXPECT_GT(level.back().x(), 0.4);           // and the vehicle did move
  EXPECT_LT(gap(level, turned), 1e-9);
  EXPECT_LT(gap(level, path(0.0, "heading")), 1e-12);
}

TEST(DynamicsSim, BadDynamicsIsAOneLineErrorNamingTheFileLineAndField) {
  const auto dir = TestDir("raven_dynamics");
  const std::string w = WriteIn(dir, "w.yaml", "duration: 1\ndynamics: rk4\n");
  ExpectOneLineError(RunIn("validate '" + w + "'", dir),
                     w + ":2:", "dynamics: unknown dynamics 'rk4' (bullet, nonlinear, linear)");
  const std::string a = WriteIn(dir, "a.yaml", "duration: 1\nactuators: {saturation: maybe}\n");
  ExpectOneLineError(RunIn("validate '" + a + "'", dir), a + ":2:", "actuators.saturation");
  const std::string b = WriteIn(dir, "b.yaml", "duration: 1\nactuators: {lag: false}\n");
  ExpectOneLineError(RunIn("validate '" + b + "'", dir), b + ":2:", "lag");
  const std::string f = WriteIn(dir, "f.yaml", "duration: 1\ndynamics: linear\nlinear: {frame: body}\n");
  ExpectOneLineError(RunIn("validate '" + f + "'", dir), f + ":3:", "linear.frame: unknown frame 'body'");
  const std::string k = WriteIn(dir, "k.yaml", "duration: 1\nlinear: {heading: true}\n");
  ExpectOneLineError(RunIn("validate '" + k + "'", dir), k + ":2:", "heading");
  const std::string ok = WriteIn(dir, "ok.yaml", "duration: 1\nvehicles:\n  - {position: [0, 0, 1]}\n");
  EXPECT_EQ(RunIn("validate '" + ok + "' --set dynamics=linear", dir).code, 0);
}

}  // namespace
}  // namespace raven::worlds
