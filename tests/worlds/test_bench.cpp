// raven bench: the quick run (the CI smoke run) writes a well-formed table
// and JSON; its errors; profiling a step changes nothing it computes. No
// test here looks at how fast anything is.
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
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
    EXPECT_GT(lo, 0.0) << name;
    EXPECT_LE(lo, med) << name;
    EXPECT_LE(med, hi) << name;
    EXPECT_FALSE(f["samples"].empty()) << name;
    EXPECT_TRUE(f["load1"].is_number()) << name;
    EXPECT_FALSE(f["unit"].get<std::string>().empty()) << name;
  }
  for (const char* s : {"physics", "mission", "ratio", "parts", "laws", "sweep", "memory", "peers"})
    EXPECT_TRUE(sections.count(s)) << s;
  EXPECT_EQ(j["targets"].size(), 5u);  // issue 17's four and the 64-vehicle memory
  for (const auto& t : j["targets"]) EXPECT_TRUE(t["met"].is_boolean());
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
