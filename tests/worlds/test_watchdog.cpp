// The state watchdog (worlds/sim/watchdog.h): a NaN put into a controller's
// state or into a force, or a runaway value, stops the run at that step with
// a diagnosis naming the vehicle, the variable and the time; through the real
// binary, exit code 3, fault.json and the time series kept.
#include "worlds/sim/watchdog.h"

#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "worlds/sim/simulation.h"
#include "tests/support/run_raven.h"

namespace raven::worlds {
namespace {

const char* kOne = "duration: 1\nvehicles:\n  - {name: solo, position: [0, 0, 1], controller: {type: mrac}}\n";

TEST(Watchdog, QuietOnAHealthyRun) {
  Simulation sim(ParseScenario(kOne, "one.yaml", {"duration=0.5"}));
  const RunSummary s = sim.run();
  EXPECT_FALSE(s.fault.has_value());
  EXPECT_EQ(s.steps, 500);
}

TEST(Watchdog, NanInAControllerStateStopsWithinOneStep) {
  Simulation sim(ParseScenario(kOne, "one.yaml"));
  for (int k = 0; k < 200; ++k) sim.step();
  ASSERT_FALSE(sim.fault());
  vehicles::InnerLoopState* s = sim.mutable_inner_state(0);
  ASSERT_NE(s, nullptr);
  ASSERT_GT(s->law.theta_hat.size(), 3);
  s->law.theta_hat(3, 0) = NAN;
  sim.step();
  ASSERT_TRUE(sim.fault());
  const Fault& f = *sim.fault();
  EXPECT_EQ(f.vehicle, 0);
  EXPECT_EQ(f.vehicle_name, "solo");
  // The law's update in that step spread the NaN: the first entry is named.
  EXPECT_EQ(f.variable.rfind("controller.theta_hat(", 0), 0u) << f.variable;
  EXPECT_TRUE(std::isnan(f.value));
  EXPECT_EQ(f.step, 201);
  EXPECT_NEAR(f.t_s, 0.201, 1e-12);
  EXPECT_EQ(f.describe(), "vehicle solo: " + f.variable + " = \"nan\" at t = 0.2010 s (step 201)");
}

TEST(Watchdog, NanInAForceStopsWithinOneStep) {
  Simulation sim(ParseScenario(kOne, "one.yaml"));
  for (int k = 0; k < 100; ++k) sim.step();
  sim.inject_force(0, Eigen::Vector3d(0, 0, NAN));
  sim.step();
  ASSERT_TRUE(sim.fault());
  EXPECT_EQ(sim.fault()->vehicle_name, "solo");
  // The body state is checked first: the NaN force made the position NaN.
  EXPECT_EQ(sim.fault()->variable.rfind("position.", 0), 0u) << sim.fault()->variable;
  EXPECT_TRUE(std::isnan(sim.fault()->value));
  EXPECT_EQ(sim.fault()->step, 101);
  // Stopped: further steps change nothing.
  const std::string hash = sim.state_hash();
  sim.step();
  EXPECT_EQ(sim.state_hash(), hash);
  EXPECT_NEAR(sim.time_s(), 0.101, 1e-12);
}

TEST(Watchdog, RunawayFiniteValueIsAFaultPastItsBound) {
  Simulation sim(ParseScenario(kOne, "one.yaml"));
  sim.step();
  sim.inject_force(0, Eigen::Vector3d(0, 0, 1e8));  // 0.5 kg: 2e5 m/s (and 200 m) after one step of 1 ms
  sim.step();
  ASSERT_TRUE(sim.fault());
  const Fault& f = *sim.fault();
  EXPECT_EQ(f.variable, "velocity.z");
  EXPECT_GT(f.value, WatchBounds{}.velocity_mps);
  EXPECT_EQ(f.bound, WatchBounds{}.velocity_mps);
}

// A command past the position bound (hover_pd flown to
// 1e300 m: its output is infinite) is a fault at once, not a run that ends
// "ok" with infinite error figures; and a non-finite control output, however
// it arose, is a fault naming the output.
TEST(Watchdog, ACommandPastTheBoundAndANonFiniteControlOutputAreFaults) {
  Simulation sim(
      ParseScenario("duration: 1\nvehicles:\n  - {name: pd, position: [0, 0, 1], "
                    "controller: {type: hover_pd, target: [1e300, 0, 1]}}\n",
                    "pd.yaml"));
  const RunSummary s = sim.run();
  ASSERT_TRUE(s.fault.has_value());
  EXPECT_EQ(s.fault->variable, "command.x");
  EXPECT_EQ(s.fault->bound, WatchBounds{}.position_m);
  EXPECT_LT(s.steps, 20);  // within the first controller period or two
  const engine::BodyState body{};
  vehicles::RotorSetState rotors;
  rotors.thrust_N.setZero();
  rotors.speed_radps.setZero();
  const vehicles::Vec4 thrusts = vehicles::Vec4::Zero();
  vehicles::Vec4 U(1.0, 0.0, NAN, 0.0);
  const Eigen::Vector4d cmd(0, 0, 1, 0);
  const std::optional<Fault> f = CheckVehicle(0, "pd", {body, rotors, thrusts, nullptr, U, cmd}, 0.5, 500);
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->variable, "control_output.U3");
  EXPECT_TRUE(std::isnan(f->value));
  U(2) = 0.0;
  EXPECT_FALSE(CheckVehicle(0, "pd", {body, rotors, thrusts, nullptr, U, cmd}, 0.5, 500).has_value());
}

TEST(Watchdog, TheRunStopsAtTheFaultAndKeepsItsResults) {
  const std::string dir = testing::TempDir() + "/raven_watchdog_run";
  std::filesystem::remove_all(dir);
  Simulation sim(
      ParseScenario(std::string(kOne) + "inject:\n  - {vehicle: solo, time: 0.3, into: controller}\n", "inj.yaml"));
  RunOptions o;
  o.out_dir = dir;
  const RunSummary s = sim.run(o);
  ASSERT_TRUE(s.fault.has_value());
  EXPECT_EQ(s.steps, 301);  // stopped in the step after the injection at t = 0.3 s
  EXPECT_EQ(s.fault->variable, "controller.theta_hat(0,0)");
  EXPECT_TRUE(std::filesystem::exists(dir + "/timeseries.csv"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/summary.json"));
  std::ifstream in(dir + "/fault.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["vehicle"], "solo");
  EXPECT_EQ(j["variable"], "controller.theta_hat(0,0)");
  EXPECT_EQ(j["value"], "nan");
  EXPECT_EQ(j["seed"], 1);
  EXPECT_NEAR(j["t_s"].get<double>(), 0.301, 1e-12);
  ASSERT_EQ(j["last_states"].size(), kFaultRows);
  EXPECT_EQ(j["columns"].size(), j["last_states"].back().size());
  EXPECT_NEAR(j["last_states"].back()[0].get<double>(), 0.301, 1e-12);  // the state at the fault comes last
  EXPECT_NEAR(j["last_states"].front()[0].get<double>(), 0.301 - 0.001 - 0.01 * (kFaultRows - 2), 1e-9);
}

using namespace testing_cli;
Result Raven(const std::string& args, const std::string& dir) { return testing_cli::RunIn(args, dir); }

TEST(Watchdog, CommandExitsThreeWithADiagnosisLine) {
  const std::string dir = testing::TempDir() + "/raven_watchdog_cli";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string w = dir + "/nan_force.yaml";
  std::ofstream(w) << kOne << "seed: 42\ninject:\n  - {vehicle: 0, time: 0.25, into: force}\n";
  const Result r = Raven("run " + w + " -q --out " + dir + "/out", dir);
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  for (const char* s :
       {"raven: numerical fault: vehicle solo: position.", "= \"nan\"", "t = 0.2510 s", "seed 42", "/out/fault.json"})
    EXPECT_NE(r.err.find(s), std::string::npos) << s << " in " << r.err;
  // The time series so far is kept, ending with the state at the fault.
  const std::string csv = Slurp(dir + "/out/timeseries.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 26 + 1);  // header, t = 0 .. 0.25, the fault row
  EXPECT_NE(csv.rfind("\n0.251,"), std::string::npos);
  const std::string summary = Slurp(dir + "/out/summary.json");
  EXPECT_NE(summary.find("\"status\": \"numerical_fault\""), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(dir + "/out/fault.json"));
}

TEST(Watchdog, CompareReportsEachFaultedRunAndExitsThree) {
  const std::string dir = testing::TempDir() + "/raven_watchdog_compare";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string w = dir + "/nan_law.yaml";
  std::ofstream(w) << "duration: 0.4\nvehicles:\n  - {name: solo, controller: {type: mrac}}\n"
                   << "inject:\n  - {vehicle: 0, time: 0.2, into: controller}\n";
  const Result r = Raven("compare " + w + " -q --inner mrac,cmrac --out " + dir + "/cmp", dir);
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 2) << r.err;  // one line per faulted run
  EXPECT_NE(r.err.find("raven: numerical fault in run mrac: vehicle solo: controller."), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("raven: numerical fault in run cmrac: vehicle solo: controller."), std::string::npos) << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir + "/cmp/mrac/fault.json"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/cmp/compare.md"));  // the table is still written
}

}  // namespace
}  // namespace raven::worlds
