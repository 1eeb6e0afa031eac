// raven bench: the quick run (the CI smoke run) writes a well-formed table
// and JSON; its errors; profiling a step changes nothing it computes. No
// test here looks at how fast anything is.
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <gtest/gtest.h>

#include "tests/support/run_raven.h"
#include <nlohmann/json.hpp>

#include "worlds/scenario/scenario.h"
#include "worlds/sim/simulation.h"

namespace fs = std::filesystem;
using namespace raven::worlds;

using namespace raven::testing_cli;

namespace {

std::string Dir() { return raven::testing_cli::TestDir("raven_bench"); }

}  // namespace

TEST(Bench, QuickRunWritesTableAndWellFormedJson) {
  const std::string dir = Dir();
  const Result r = Sh(Bin() + " bench --quick --out " + dir + "/bench.json --worlds " + Src() + "/worlds", dir);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("load average"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("load average at the end"), std::string::npos) << r.out;
  const nlohmann::json j = nlohmann::json::parse(Slurp(dir + "/bench.json"));
  for (const char* k : {"build", "date", "cores", "repetitions", "loadavg_start", "loadavg_end", "figures", "targets"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_TRUE(j["quick"].get<bool>());
  std::set<std::string> sections;
  for (const auto& f : j["figures"]) {
    const std::string name = f["section"].get<std::string>() + ": " + f["name"].get<std::string>();
    sections.insert(f["section"].get<std::string>());
    ASSERT_TRUE(f["median"].is_number()) << name;
    const double med = f["median"], lo = f["min"], hi = f["max"];
    EXPECT_TRUE(std::isfinite(med) && std::isfinite(lo) && std::isfinite(hi)) << name;
    // A difference of two timings ("X over Y") may come out negative in
    // the noise of a loaded machine; every other figure is a positive rate.
    if (name.find(" over ") == std::string::npos) {
      EXPECT_GT(lo, 0.0) << name;
    }
    EXPECT_LE(lo, med) << name;
    EXPECT_LE(med, hi) << name;
    EXPECT_FALSE(f["samples"].empty()) << name;
    EXPECT_TRUE(f["load1"].is_number()) << name;
    EXPECT_FALSE(f["unit"].get<std::string>().empty()) << name;
  }
  for (const char* s : {"physics", "mission", "ratio", "parts", "setup", "laws", "sweep", "memory", "peers", "env"})
    EXPECT_TRUE(sections.count(s)) << s;
  // The full run's child-process sections are not in a --quick run unless named.
  EXPECT_FALSE(sections.count("sweep2880"));
  EXPECT_FALSE(sections.count("plot"));
  EXPECT_EQ(j["targets"].size(), 5u);  // the four of worlds/PERFORMANCE.md and the 64-vehicle memory
  for (const auto& t : j["targets"]) EXPECT_TRUE(t["met"].is_boolean());
}

// The setup section's breakdown of a sweep mission: every part well-formed,
// the parts inside the construction no larger than it, the share a percentage.
TEST(Bench, SetupSectionBreaksDownASweepMission) {
  const std::string dir = Dir();
  const Result r = Sh(
      Bin() + " bench --quick --only setup --reps 1 --out " + dir + "/setup.json --worlds " + Src() + "/worlds", dir);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  const nlohmann::json j = nlohmann::json::parse(Slurp(dir + "/setup.json"));
  std::map<std::string, double> med;
  for (const auto& f : j["figures"]) {
    ASSERT_EQ(f["section"], "setup");
    const std::string name = f["name"].get<std::string>();
    med[name] = f["median"].get<double>();
    EXPECT_TRUE(std::isfinite(f["median"].get<double>())) << name;
    EXPECT_LE(f["min"].get<double>(), f["max"].get<double>()) << name;
  }
  for (const char* k :
       {"parse: PointSpec", "construction: Simulation(spec), all of it", "  room: floor, walls, pillar",
        "  inner loops: 4 x baseline", "  inner loops: 4 x mrac", "  rest: Bullet world",
        "flight: steps to 10 s after the failure, summary", "setup share of a mission: (parse + construction) / all"}) {
    bool found = false;
    for (const auto& [name, v] : med)
      if (name.rfind(k, 0) == 0) {
        found = true;
        EXPECT_GT(v, 0.0) << name;
      }
    EXPECT_TRUE(found) << k << "\n" << r.out;
  }
  EXPECT_NE(r.out.find("dead-zone hover noise, first in a process: "), std::string::npos) << r.out;
  const double share = med["setup share of a mission: (parse + construction) / all"];
  EXPECT_GT(share, 0.0);
  EXPECT_LT(share, 100.0);
}

// The targets' sweep-of-2880 and raven plot rows: run as child processes of
// the same binary, each printed and written with its target. Under --quick
// the sweep flies 32 of the 2880 missions and the target reads the
// extrapolation. Only that the figures and targets exist and are
// well-formed is checked, never how fast.
TEST(Bench, SweepOf2880AndPlotPrintTheirTargets) {
  const std::string dir = Dir();
  const Result r =
      Sh(Bin() + " bench --quick --only sweep2880,plot --reps 1 --out " + dir + "/b.json --worlds " + Src() + "/worlds",
         dir);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("| sweep2880 | running 32 missions on"), std::string::npos) << r.out;
  const nlohmann::json j = nlohmann::json::parse(Slurp(dir + "/b.json"));
  const bool gnuplot = Sh("command -v gnuplot", dir).code == 0;
  std::map<std::string, nlohmann::json> fig;
  for (const auto& f : j["figures"]) fig[f["section"].get<std::string>() + ": " + f["name"].get<std::string>()] = f;
  const std::string wall = "sweep2880: thesis grid, 32 missions, ", extra =
                                                                        "sweep2880: thesis grid, 2880 missions, "
                                                                        "extrapolated from 32";
  ASSERT_TRUE(fig.count(extra)) << r.out;
  int sweep_figures = 0;
  for (const auto& [name, f] : fig)
    if (name.rfind("sweep2880: ", 0) == 0) {
      ++sweep_figures;
      EXPECT_GT(f["median"].get<double>(), 0.0) << name;
      EXPECT_EQ(f["params"]["missions"], 32) << name;
      EXPECT_TRUE(f["params"]["extrapolated"].get<bool>()) << name;
      EXPECT_NE(f["params"]["command"].get<std::string>().find("--loss 0.75,0.8 --combos all"), std::string::npos);
    }
  EXPECT_EQ(sweep_figures, 5);  // command wall, missions/s, x real time, fixed cost, the extrapolation
  std::map<std::string, nlohmann::json> target;
  for (const auto& t : j["targets"]) target[t["target"].get<std::string>()] = t;
  ASSERT_TRUE(target.count("sweep of 2880 missions, all cores [s] (extrapolated)")) << j["targets"].dump();
  const auto& ts = target["sweep of 2880 missions, all cores [s] (extrapolated)"];
  EXPECT_EQ(ts["goal"], 60);
  EXPECT_FALSE(ts["at_least"].get<bool>());
  EXPECT_EQ(ts["figure"], extra);
  EXPECT_TRUE(ts["met"].is_boolean());
  EXPECT_NE(r.out.find("target sweep of 2880 missions, all cores [s] (extrapolated)"), std::string::npos) << r.out;
  if (!gnuplot) {
    EXPECT_EQ(j["targets"].size(), 1u);
    EXPECT_NE(r.out.find("| plot      | skipped: gnuplot is not on PATH"), std::string::npos) << r.out;
    return;
  }
  EXPECT_EQ(j["targets"].size(), 2u);
  const std::string plot = "plot: raven plot of a 30 s, 3-vehicle run (default.yaml)";
  ASSERT_TRUE(fig.count(plot)) << r.out;
  EXPECT_GT(fig[plot]["median"].get<double>(), 0.0);
  EXPECT_EQ(fig[plot]["samples"].size(), 1u);
  EXPECT_GT(fig[plot]["params"]["files"].get<int>(), 0);
  ASSERT_TRUE(target.count("raven plot, 30 s, 3 vehicles [s]")) << j["targets"].dump();
  EXPECT_EQ(target["raven plot, 30 s, 3 vehicles [s]"]["goal"], 2);
  EXPECT_EQ(target["raven plot, 30 s, 3 vehicles [s]"]["figure"], plot);
  EXPECT_NE(r.out.find("target raven plot, 30 s, 3 vehicles [s]"), std::string::npos) << r.out;
}

TEST(Bench, BadOptionsExit2WithOneLine) {
  const std::string dir = Dir();
  Result r = Sh(Bin() + " bench --quick --only physics,nope", dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err.rfind("raven: error: --only: unknown section 'nope'", 0), 0u) << r.err;
  r = Sh(Bin() + " bench --quick --out " + dir + "/no/such/folder/b.json", dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err.rfind("raven: error: --out:", 0), 0u) << r.err;
  r = Sh(Bin() + " bench --quick --reps 0", dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err.rfind("raven: error: --reps:", 0), 0u) << r.err;
  r = Sh(Bin() + " bench --quick --worlds " + dir + "/nowhere", dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err.rfind("raven: error: --worlds:", 0), 0u) << r.err;
}

TEST(Bench, ProfilingAStepChangesNothing) {
  std::ifstream in(Src() + "/worlds/circle_pillar.yaml");
  std::stringstream ss;
  ss << in.rdbuf();
  const WorldSpec spec = ParseScenario(ss.str(), "circle_pillar.yaml", {"duration=3", "failures.0.phase=-2.9"});
  Simulation a(spec), b(spec);
  StepProfile p;
  b.set_profile(&p);
  const RunSummary ra = a.run(), rb = b.run();
  EXPECT_EQ(ra.state_hash, rb.state_hash);
  EXPECT_EQ(ra.swarm.d_min_m, rb.swarm.d_min_m);
  EXPECT_EQ(p.steps, rb.steps);
  EXPECT_EQ(p.law_updates, 4 * 300);
  EXPECT_EQ(p.separation_queries, 300);
  EXPECT_GT(p.physics_s, 0.0);
  EXPECT_GT(p.propwash_s, 0.0);
  EXPECT_GT(p.separations_s, 0.0);
}

// Timing a simulation's construction (SetupProfile) changes nothing it
// builds or flies; every part is filled, each inside its whole.
TEST(Bench, ProfilingTheSetupChangesNothing) {
  std::ifstream in(Src() + "/worlds/circle_pillar.yaml");
  std::stringstream ss;
  ss << in.rdbuf();
  const WorldSpec spec = ParseScenario(ss.str(), "circle_pillar.yaml",
                                       {"duration=3", "failures.0.phase=-2.9", "vehicles.0.controller.type=mrac"});
  SetupProfile p;
  Simulation a(spec), b(spec, &p);
  const RunSummary ra = a.run(), rb = b.run();
  EXPECT_EQ(ra.state_hash, rb.state_hash);
  EXPECT_EQ(ra.swarm.d_min_m, rb.swarm.d_min_m);
  EXPECT_EQ(p.loops, 4);
  EXPECT_GT(p.room_s, 0.0);
  EXPECT_GT(p.loops_s, 0.0);
  EXPECT_GT(p.hover_noise_s, 0.0);  // the look-up (a's construction filled the in-process table)
  EXPECT_GE(p.vehicles_s, p.loops_s + p.hover_noise_s);
}
