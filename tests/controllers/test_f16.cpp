#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include <CLI/CLI.hpp>

#include "worlds/experiments/f16/f16.h"
#include "worlds/cli/commands.h"

namespace rf = raven::f16;
namespace rc = raven::control;

TEST(F16, CommandIsBoundedAndTimeVarying) {
  double lo = 1, hi = -1;
  for (double t = 0; t < 40; t += 0.01) {
    lo = std::min(lo, rf::AlphaCommand(t));
    hi = std::max(hi, rf::AlphaCommand(t));
  }
  EXPECT_LE(hi, 0.1 + 1e-12);
  EXPECT_GE(lo, -0.1 - 1e-12);
  EXPECT_GT(hi - lo, 0.1);
}

TEST(F16, DelayNotMultipleOfStepIsRejectedByName) {
  rf::BenchmarkOptions o;
  o.delay = 0.085;
  try {
    o.validate();
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("delay"), std::string::npos) << e.what();
  }
}

TEST(F16, TunedFileRoundTrips) {
  const std::string path = (std::filesystem::temp_directory_path() / "raven_f16_tuned_test.json").string();
  rf::TunedSet set{{"MRAC", {{"gamma_theta", 1234.5}, {"gamma_Lambda", 0.25}}},
                   {"TDR", {{"rho_0", 2.0}, {"gamma_c", 7.0}}}};
  rf::WriteTuned(path, set, rf::BenchmarkOptions{}, 10);
  EXPECT_EQ(rf::ReadTuned(path), set);
  std::remove(path.c_str());
  EXPECT_THROW(rf::ReadTuned(path), std::runtime_error);
}

TEST(F16, BgfConfigBoundCoversInitialGain) {
  const rf::Benchmark b = rf::MakeBenchmark(0.08);
  rf::BenchmarkOptions o;
  const auto c = rf::MakeConfig(rc::Law::TDR, {{"gamma_theta", 100.0}, {"gamma_0_margin", 0.5}}, b, o);
  rc::DelayedPlant p = b.nominal;
  EXPECT_NO_THROW(rc::CompileAdaptive(c, p, b.lqr.K_x, o.dT));
  EXPECT_GT(c.gamma_0, 100.0);
}

TEST(F16, TunerSpendsExactlyItsBudget) {
  rf::BenchmarkOptions o;
  o.duration = 5.0;
  const rf::Benchmark b = rf::MakeBenchmark(o.delay);
  const rf::RunSummary star = rf::RunLqrStar(b, o);
  rf::TuneOptions t;
  t.budget = 25;
  t.verbose = false;
  const rf::TuneResult r = rf::Tune(rc::Law::MRAC, b, o, star, t);
  EXPECT_EQ(r.evaluations, 25);
  EXPECT_TRUE(std::isfinite(r.J));
}

namespace {
int RunCli(std::vector<std::string> args) {
  CLI::App app{"test"};
  raven::worlds::AddF16Command(app);
  std::vector<const char*> argv{"raven"};
  for (auto& a : args) argv.push_back(a.c_str());
  try {
    app.parse(static_cast<int>(argv.size()), argv.data());
  } catch (const CLI::ParseError& e) {
    return e.get_exit_code();
  }
  return 0;
}
}  // namespace

TEST(F16, BadCommandLineGivesNonZeroExit) {
  EXPECT_NE(RunCli({"f16", "--delay", "0.085"}), 0);  // not a multiple of dT
  EXPECT_NE(RunCli({"f16", "--delay", "-1"}), 0);
  EXPECT_NE(RunCli({"f16", "--delay", "abc"}), 0);
  EXPECT_NE(RunCli({"f16"}), 0);  // nothing to do
  EXPECT_NE(RunCli({"f16", "--delay", "0.08", "--tuned", "/nonexistent/file.json"}), 0);
}
