// raven margin / df / gains through the real binary: outputs, brackets and
// one-line errors (exit code 2); and the scenario key design_delay.
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "worlds/scenario/scenario.h"
#include "worlds/sim/simulation.h"
#include "tests/support/run_raven.h"

namespace {

using namespace raven::testing_cli;

std::string Dir() { return raven::testing_cli::TestDir("raven_analysis_cli"); }
Result RunRaven(const std::string& args) { return raven::testing_cli::RunIn(args, Dir()); }

// Parses "stable at X ms, unstable at Y ms" from a margin report.
bool Bracket(const std::string& out, double& lo, double& hi) {
  const auto p = out.find("(stable at ");
  if (p == std::string::npos) return false;
  return std::sscanf(out.c_str() + p, "(stable at %lf ms, unstable at %lf ms)", &lo, &hi) == 2;
}

}  // namespace

TEST(AnalysisCli, DfReportsNoLimitCycleAndInfiniteGainMargin) {
  const Result r = RunRaven("df --am -4 --gamma 20 --sigma 1 --no-sim --out " + Dir() + "/df");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("limit cycle: none"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("gain margin: infinite"), std::string::npos) << r.out;
  // Closed form: w_c^2 = (sqrt(a_m^4 + 4 gamma^2) - a_m^2) / 2, PM = atan(|a_m| / w_c).
  const double wc = std::sqrt((std::sqrt(256.0 + 1600.0) - 16.0) / 2.0);
  const double pm = std::atan(4.0 / wc) * 180.0 / 3.14159265358979323846;
  const auto p = r.out.find("phase margin (worst case N = gamma): ");
  ASSERT_NE(p, std::string::npos) << r.out;
  double got = 0;
  ASSERT_EQ(std::sscanf(r.out.c_str() + p, "phase margin (worst case N = gamma): %lf", &got), 1);
  EXPECT_NEAR(got, pm, 0.01);
  EXPECT_TRUE(std::filesystem::exists(Dir() + "/df/fig4_5_nyquist.png"));
  EXPECT_TRUE(std::filesystem::exists(Dir() + "/df/df.md"));
}

TEST(AnalysisCli, DfBadInputs) {
  ExpectOneLineError(RunRaven("df --am 1 --no-sim --out " + Dir()), "raven: error: --am:", "and < 0");
  ExpectOneLineError(RunRaven("df --sigma -1 --no-sim --out " + Dir()), "raven: error: --sigma:", "> 0");
  ExpectOneLineError(RunRaven("df --gammas 1,x --no-sim --out " + Dir()), "raven: error: --gammas:", "list");
}

TEST(AnalysisCli, MarginF16LqrStarBracket) {
  const Result r = RunRaven("margin f16 --controller lqrstar --tolerance 0.005 --out " + Dir() + "/m");
  ASSERT_EQ(r.code, 0) << r.err;
  double lo = 0, hi = 0;
  ASSERT_TRUE(Bracket(r.out, lo, hi)) << r.out;
  EXPECT_LT(lo, hi);
  EXPECT_LE(hi - lo, 5.0 + 1e-9);
  EXPECT_GT(lo, 80.0);  // LQR* is stable at the design delay
  EXPECT_TRUE(std::filesystem::exists(Dir() + "/m/margin.md"));
  EXPECT_TRUE(std::filesystem::exists(Dir() + "/m/probes.csv"));
}

TEST(AnalysisCli, MarginF16TdrReportsTheoryMargin) {
  const Result r = RunRaven("margin f16 --controller tdr --tolerance 0.01 --omega-bound 10 --omega-f-bound 10 --out " +
                            Dir() + "/m");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("theory margin (4.74) with ||omega|| <= 10, ||omega_f|| <= 10 (stated)"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("tau* = "), std::string::npos);
}

TEST(AnalysisCli, MarginBadInputs) {
  ExpectOneLineError(RunRaven("margin f16 --controller nosuch --out " + Dir()),
                     "raven: error: --controller:", "unknown law");
  ExpectOneLineError(RunRaven("margin f16 --controller tdr --omega-bound -1 --out " + Dir()),
                     "raven: error: --omega-bound:", "must be >= 0");
  ExpectOneLineError(RunRaven("margin f16 --controller tdr --omega-f-bound -2 --out " + Dir()),
                     "raven: error: --omega-f-bound:", "must be >= 0");
  ExpectOneLineError(RunRaven("margin f16 --controller mrac --design-delay 0.085 --out " + Dir()),
                     "raven: error: --design-delay:", "multiple");
  ExpectOneLineError(RunRaven("margin /nonexistent/world.yaml --controller mrac"),
                     "raven: error: PLANT_OR_WORLD:", "neither");
}

TEST(AnalysisCli, MarginOnAQuadrotorWorld) {
  const Result r = RunRaven("margin " + Src() +
                            "/worlds/margin_hover.yaml --controller baseline --duration 8 "
                            "--tolerance 0.004 --out " +
                            Dir() + "/w");
  ASSERT_EQ(r.code, 0) << r.err;
  double lo = 0, hi = 0;
  ASSERT_TRUE(Bracket(r.out, lo, hi)) << r.out;
  EXPECT_GE(lo, 40.0);  // stable at its design delay
  EXPECT_LE(hi - lo, 4.0 + 1e-9);
}

TEST(AnalysisCli, DesignDelayIsValidated) {
  ExpectOneLineError(RunRaven("validate " + Src() + "/worlds/margin_hover.yaml --set design_delay=0.0405"),
                     "--set design_delay: error:", "not a whole multiple");
}

TEST(AnalysisCli, GainsPrintsEachIngredient) {
  const Result r = RunRaven("gains f16");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* s : {"tau_min", "||B^T P||", "r_max = 0.1", "Gamma_0", "theta_bar*", "vartheta"})
    EXPECT_NE(r.out.find(s), std::string::npos) << s << "\n" << r.out;
  const Result w = RunRaven("gains " + Src() + "/worlds/margin_hover.yaml");
  ASSERT_EQ(w.code, 0) << w.err;
  EXPECT_NE(w.out.find("vehicle q1"), std::string::npos) << w.out;
  ExpectOneLineError(RunRaven("gains f16 --lambda-bar 0"), "raven: error: --lambda-bar:", "> 0");
}

// design_delay: the inner loop is compiled for it, the actuator delay line uses delay.
TEST(AnalysisCli, DesignDelayDecouplesTheLawFromThePlant) {
  const std::string yaml =
      "duration: 1\ndelay: 0.06\ndesign_delay: 0.04\nvehicles:\n  - position: [0, 0, 1]\n"
      "    controller: {type: cmrac, target: [0, 0, 1]}\n";
  const raven::worlds::WorldSpec spec = raven::worlds::ParseScenario(yaml, "test");
  EXPECT_DOUBLE_EQ(spec.loop_delay.delay_s, 0.06);
  EXPECT_DOUBLE_EQ(raven::worlds::DesignDelay(spec), 0.04);
  raven::worlds::Simulation sim(spec);
  ASSERT_NE(sim.inner_model(0), nullptr);
  EXPECT_DOUBLE_EQ(sim.inner_model(0)->model.tau, 0.04);  // CMRAC models the delay: the design one
  const raven::worlds::WorldSpec same = raven::worlds::ParseScenario(
      "duration: 1\ndelay: 0.06\nvehicles:\n  - position: [0, 0, 1]\n"
      "    controller: {type: cmrac, target: [0, 0, 1]}\n",
      "test");
  EXPECT_DOUBLE_EQ(raven::worlds::DesignDelay(same), 0.06);  // default: the true delay
}

TEST(AnalysisCli, CandidatesReportUnreachableDesignsAndWriteTheFigures) {
  // omega bound 100: condition (i) caps tau* near 4 ms even with gamma_0 = 0.
  const Result r = RunRaven(
      "margin f16 --candidates --designs 5,1 --budget 0 --omega-bound 100 --omega-f-bound 1 "
      "--out " +
      Dir() + "/c");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("| 1 | 5 | - |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("out of reach: condition (i) of (4.74)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| 2 | 1 | "), std::string::npos) << r.out;
  for (const char* f : {"candidates.md", "candidates.csv", "fig4_13_j2.png", "fig4_14_margins.png"})
    EXPECT_TRUE(std::filesystem::exists(Dir() + "/c/" + f)) << f;
  ExpectOneLineError(RunRaven("margin f16 --candidates --budget -1 --out " + Dir()), "raven: error: --budget:", ">= 0");
}

TEST(AnalysisCli, ACandidateFileReproducesItsMargins) {
  const std::string d = Dir();
  const std::string bounds = " --omega-bound 9 --omega-f-bound 9";
  ASSERT_EQ(RunRaven("margin f16 --candidates --designs 30 --budget 0" + bounds + " --out " + d + "/c").code, 0);
  std::ifstream csv(d + "/c/candidates.csv");
  std::string header, row;
  std::getline(csv, header);
  std::getline(csv, row);
  std::vector<double> v;
  std::stringstream ss(row);
  for (std::string f; std::getline(ss, f, ',');) v.push_back(std::atof(f.c_str()));
  ASSERT_GE(v.size(), 10u) << row;
  const Result r =
      RunRaven("margin f16 --controller tdr --tuned " + d + "/c/candidate_1.json" + bounds + " --out " + d + "/m");
  ASSERT_EQ(r.code, 0) << r.err;
  double lo = 0, hi = 0;
  ASSERT_TRUE(Bracket(r.out, lo, hi)) << r.out;
  // The same runs: the same bracket, up to the report's 4 significant digits.
  EXPECT_NEAR(lo, 1000 * v[8], 0.051);
  EXPECT_NEAR(hi, 1000 * v[9], 0.051);
  const auto p = r.out.find("**tau* = ");
  ASSERT_NE(p, std::string::npos) << r.out;
  double tau_star = 0;
  ASSERT_EQ(std::sscanf(r.out.c_str() + p, "**tau* = %lf ms", &tau_star), 1);
  EXPECT_NEAR(tau_star, 30.0, 0.01);  // the design margin the candidate was built for
}
