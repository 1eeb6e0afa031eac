// raven sweep: grid decoding, reproducibility however the work is split
// (threads, MPI ranks, a kill and --resume), the regions table, the re-run of
// one row, and the command's errors.
#include "worlds/experiments/sweep.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/log.h"
#include "tests/support/run_raven.h"

namespace fs = std::filesystem;
using namespace raven::worlds;

using namespace raven::testing_cli;

namespace {

std::string Dir() { return raven::testing_cli::TestDir("raven_sweep"); }

// A short version of the pillar mission: an 8 s lap, 2 s flown after the failure.
const char* kGrid =
    " --theta-fail -3.14159:3.14159:4 --severity 0.5 --combos bi-bo,ai-ao --after-failure 2 "
    "--set formation.omega=0.8 -q --no-plot";
std::string World() { return Src() + "/worlds/circle_pillar.yaml"; }

}  // namespace

TEST(SweepParse, ThetaRangeIsHalfOpenAndChecked) {
  const std::vector<double> t = ParseThetaList("-3.14159:3.14159:360");
  ASSERT_EQ(t.size(), 360u);
  EXPECT_DOUBLE_EQ(t.front(), -3.14159);
  EXPECT_NEAR(t[1] - t[0], 2 * 3.14159 / 360, 1e-12);
  EXPECT_LT(t.back(), 3.14159);  // the end of a circle is its start
  EXPECT_EQ(ParseThetaList("0.5,-1").size(), 2u);
  for (const char* bad : {"1:0:0", "0:1:0", "0:1:2.5", "a:1:3", "0:1", "-4:0:3", "0,nan", ""}) {
    try {
      ParseThetaList(bad);
      ADD_FAILURE() << "accepted " << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("--theta-fail"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(ParseSeverityList("1.01"), std::invalid_argument);
  EXPECT_EQ(ParseSeverityList("1.0").size(), 1u);  // a rotor lost completely
  EXPECT_THROW(ParseSeverityList("-0.1"), std::invalid_argument);
  EXPECT_EQ(ParseSeverityList("0.75, 0.8").size(), 2u);
}

TEST(SweepParse, CombosAndSetAxes) {
  const auto all = ParseCombos("all");
  ASSERT_EQ(all.size(), 4u);
  EXPECT_EQ(all[0].inner, "baseline");
  EXPECT_FALSE(all[0].adaptive_outer);
  EXPECT_EQ(all[3].inner, "mrac");
  EXPECT_TRUE(all[3].adaptive_outer);
  EXPECT_EQ(ParseCombos("cmrac-ao")[0].inner, "cmrac");
  EXPECT_THROW(ParseCombos("xx-bo"), std::invalid_argument);
  EXPECT_THROW(ParseCombos("bi-xo"), std::invalid_argument);
  EXPECT_THROW(ParseCombos("bi-bo,bi-bo"), std::invalid_argument);
  const SweepAxis a = ParseSetAxis("noise.position=[0, 0.001],0.002");
  EXPECT_EQ(a.key, "noise.position");
  ASSERT_EQ(a.values.size(), 2u);
  EXPECT_EQ(a.values[0], "[0, 0.001]");
  EXPECT_THROW(ParseSetAxis("novalue"), std::invalid_argument);
  EXPECT_THROW(ParseSetAxis("k=1,,2"), std::invalid_argument);
}

TEST(SweepGrid, EveryIndexDecodesToItsOwnPointAndSeedsIgnoreTheCombination) {
  SweepDefinition d;
  d.theta_rad = {-1, 0, 1};
  d.severity = {0.5, 0.75};
  d.combos = ParseCombos("all");
  d.sets = {ParseSetAxis("delay=0,0.04")};
  d.seeds = 2;
  ASSERT_EQ(d.size(), 3 * 2 * 4 * 2 * 2);
  std::set<std::vector<int>> seen;
  for (long long i = 0; i < d.size(); ++i) {
    const SweepPoint p = DecodePoint(d, i);
    EXPECT_TRUE(seen.insert({p.theta, p.severity, p.combo, p.sets[0], p.seed_rep}).second) << i;
    // The same point under another combination has the same seed...
    const SweepPoint q = DecodePoint(d, i % 6 + (i / 24) * 24);  // combo 0, same theta/severity/set/seed
    EXPECT_EQ(q.theta, p.theta);
    EXPECT_EQ(q.severity, p.severity);
    EXPECT_EQ(p.mission_seed, q.mission_seed) << i;
  }
  // ... and another theta or replicate another one.
  EXPECT_NE(DecodePoint(d, 0).mission_seed, DecodePoint(d, 1).mission_seed);
  EXPECT_NE(DecodePoint(d, 0).mission_seed, DecodePoint(d, 48).mission_seed);
  EXPECT_THROW(DecodePoint(d, d.size()), std::out_of_range);
  // A different sweep seed moves every mission seed.
  SweepDefinition e = d;
  e.seed = 2;
  EXPECT_NE(DecodePoint(d, 5).mission_seed, DecodePoint(e, 5).mission_seed);
}

// Without --loss the grid flies the scenario's own failure: the table says
// which loss that is (and the lambda it leaves), not "-".
TEST(SweepRegions, TheScenariosOwnLossIsShownWhenTheGridHasNoLossAxis) {
  SweepDefinition d;
  d.world_path = "own.yaml";
  d.world_text =
      "formation: {vehicles: 3}\nvehicles: [{params: draganflyer, thrust_to_weight: 2.5}]\n"
      "failures:\n  - {vehicle: 0, rotor: 3, loss: 0.5, phase: -0.79}\n";
  d.theta_rad = ParseThetaList("-1:1:2");
  d.combos = ParseCombos("bi-bo");
  EXPECT_EQ(ScenarioLossText(d), "0.5");
  const std::vector<std::string> cols = RunColumns(d);
  auto col = [&](const std::string& n) { return std::find(cols.begin(), cols.end(), n) - cols.begin(); };
  std::vector<SweepRow> rows;
  for (int k = 0; k < 2; ++k) {
    SweepRow r;
    r.index = k;
    r.fields.assign(cols.size(), "0");
    r.fields[col("index")] = std::to_string(k);
    r.fields[col("theta_fail_rad")] = k ? "1" : "-1";
    r.fields[col("loss")] = "";
    r.fields[col("combo")] = "bi-bo";
    r.fields[col("status")] = "ok";
    r.fields[col("reason")] = "";
    rows.push_back(r);
  }
  const RegionTable t = ComputeRegions(d, rows);
  EXPECT_NE(t.markdown.find("| 50% (0.50), the scenario's | bi-bo |"), std::string::npos) << t.markdown;
  // With a --loss axis the row's own loss, as before.
  d.severity = {0.75};
  for (auto& r : rows) r.fields[col("loss")] = "0.75";
  EXPECT_NE(ComputeRegions(d, rows).markdown.find("| 75% (0.25) | bi-bo |"), std::string::npos);
}

TEST(SweepRegions, SharesAndArcsIncludingOneThroughPlusMinusPi) {
  SweepDefinition d;
  d.theta_rad = ParseThetaList("-3.14159265358979:3.14159265358979:8");  // 45 deg apart
  d.combos = ParseCombos("bi-bo");
  const std::vector<std::string> cols = RunColumns(d);
  auto col = [&](const std::string& n) { return std::find(cols.begin(), cols.end(), n) - cols.begin(); };
  std::vector<SweepRow> rows;
  // Collisions at samples 0, 1 (pillar) and 7 (trailing): one arc wrapping through +-pi; sample 4 failed.
  for (int k = 0; k < 8; ++k) {
    SweepRow r;
    r.index = k;
    r.fields.assign(cols.size(), "0");
    r.fields[col("index")] = std::to_string(k);
    char th[32];
    std::snprintf(th, sizeof th, "%.10g", d.theta_rad[k]);  // as runs.csv writes it
    r.fields[col("theta_fail_rad")] = th;
    r.fields[col("loss")] = "";
    r.fields[col("combo")] = "bi-bo";
    r.fields[col("status")] = k == 4 ? "error" : "ok";
    r.fields[col("reason")] = "";
    r.fields[col("d_min_m")] = std::to_string(1.0 + k);
    const bool pillar = k == 0 || k == 1, trailing = k == 7;
    r.fields[col("c_pillar")] = pillar ? "1" : "0";
    r.fields[col("c_trailing")] = trailing ? "2" : "0";
    r.fields[col("collisions")] = pillar ? "1" : trailing ? "2" : "0";
    rows.push_back(r);
  }
  const RegionTable t = ComputeRegions(d, rows);
  ASSERT_EQ(t.json.size(), 1u);
  const auto& g = t.json[0];
  EXPECT_EQ(g["missions"], 8);
  EXPECT_EQ(g["failed"], 1);
  EXPECT_NEAR(g["classes"]["any"]["share"].get<double>(), 3.0 / 7.0, 1e-12);
  EXPECT_NEAR(g["classes"]["pillar"]["share"].get<double>(), 2.0 / 7.0, 1e-12);
  EXPECT_NEAR(g["classes"]["trailing"]["share"].get<double>(), 1.0 / 7.0, 1e-12);
  const auto arcs = g["classes"]["any"]["arcs_rad"];
  ASSERT_EQ(arcs.size(), 1u) << arcs.dump();
  EXPECT_NEAR(arcs[0][0].get<double>(), d.theta_rad[7], 1e-9);  // starts at 135 deg...
  EXPECT_NEAR(arcs[0][1].get<double>(), d.theta_rad[1], 1e-9);  // ... ends at -135 deg
  EXPECT_EQ(g["classes"]["pillar"]["arcs_rad"].size(), 1u);
  EXPECT_NE(t.markdown.find("| 8 (1 failed) |"), std::string::npos) << t.markdown;
  EXPECT_NE(t.markdown.find("42.9%"), std::string::npos) << t.markdown;
  // The arcs in the unit --theta-fail takes (rad), degrees beside them.
  EXPECT_NE(t.markdown.find("bi-bo: [2.356, -2.356] rad (135 to -135 deg)"), std::string::npos) << t.markdown;
}

TEST(SweepRun, AFailingMissionIsARowWithItsReason) {
  SweepDefinition d;
  d.world_path = "broken.yaml";
  d.world_text = "duration: [1, 2]\n";
  const SweepRow r = RunPoint(d, 0);
  const auto cols = RunColumns(d);
  const size_t st = std::find(cols.begin(), cols.end(), "status") - cols.begin();
  ASSERT_EQ(r.fields.size(), cols.size());
  EXPECT_EQ(r.fields[st], "error");
  EXPECT_NE(r.fields[st + 1].find("broken.yaml:1:"), std::string::npos) << r.fields[st + 1];
  EXPECT_NE(r.fields[st + 1].find("duration"), std::string::npos) << r.fields[st + 1];
}

TEST(SweepRun, OneAndTwoThreadsWriteTheSameRunsAndRegions) {
  const std::string d = Dir();
  const Result a = Sh(Bin() + " sweep " + World() + kGrid + " -j 1 --out " + d + "/j1", d);
  ASSERT_EQ(a.code, 0) << a.err;
  const Result b = Sh(Bin() + " sweep " + World() + kGrid + " -j 2 --out " + d + "/j2", d);
  ASSERT_EQ(b.code, 0) << b.err;
  const std::string runs = Slurp(d + "/j1/runs.csv");
  EXPECT_EQ(Lines(runs), 1 + 8);
  EXPECT_EQ(runs, Slurp(d + "/j2/runs.csv"));
  EXPECT_EQ(Slurp(d + "/j1/regions.csv"), Slurp(d + "/j2/regions.csv"));
  EXPECT_EQ(Slurp(d + "/j1/regions.md"), Slurp(d + "/j2/regions.md"));
  EXPECT_EQ(runs.find(",error,"), std::string::npos);
  EXPECT_EQ(Lines(Slurp(d + "/j1/timing.csv")), 1 + 8);
  // The table is printed at the end, and the missions fly only until 2 s after the failure.
  EXPECT_NE(a.out.find("| 50% (0.50) | ai-ao |"), std::string::npos) << a.out;
  EXPECT_NE(a.out.find("8 missions: 8 flown now"), std::string::npos) << a.out;
}

TEST(SweepRun, KilledHalfWayAndResumedGivesTheSameFiles) {
  const std::string d = Dir();
  const std::string grid = std::string(
      " --theta-fail -3.14159:3.14159:8 --severity 0.5 --combos bi-bo,ai-ao "
      "--after-failure 2 --set formation.omega=0.8 -q --no-plot -j 1");
  const Result full = Sh(Bin() + " sweep " + World() + grid + " --out " + d + "/full", d);
  ASSERT_EQ(full.code, 0) << full.err;
  // Start the same sweep, kill it (SIGKILL) once about half of its rows are in.
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string cmd = "exec " + Bin() + " sweep " + World() + grid + " --out " + d + "/cut > /dev/null 2>&1";
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  const auto t0 = std::chrono::steady_clock::now();
  int rows = 0;
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120)) {
    rows = Lines(Slurp(d + "/cut/runs.journal")) - 1;
    if (rows >= 8) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the sweep finished before it could be killed";
  EXPECT_FALSE(fs::exists(d + "/cut/runs.csv"));
  const int kept = Lines(Slurp(d + "/cut/runs.journal")) - 1;
  EXPECT_GE(kept, 8);
  EXPECT_LT(kept, 16);
  // Without --resume the folder is refused; with it only the missing rows fly.
  const Result again = Sh(Bin() + " sweep " + World() + grid + " --out " + d + "/cut", d);
  EXPECT_EQ(again.code, 2);
  EXPECT_NE(again.err.find("--resume"), std::string::npos) << again.err;
  const Result res = Sh(Bin() + " sweep " + World() + grid + " --out " + d + "/cut --resume", d);
  ASSERT_EQ(res.code, 0) << res.err;
  EXPECT_NE(res.out.find(std::to_string(16 - kept) + " flown now, " + std::to_string(kept) + " from an earlier run"),
            std::string::npos)
      << res.out;
  for (const char* f : {"runs.csv", "regions.csv", "regions.md"})
    EXPECT_EQ(Slurp(d + "/full/" + f), Slurp(d + "/cut/" + f)) << f;
  // A resume with another grid is refused.
  const Result other = Sh(Bin() + " sweep " + World() + " --theta-fail 0,1 --out " + d + "/cut --resume -q", d);
  EXPECT_EQ(other.code, 2);
  EXPECT_NE(other.err.find("theta_fail_rad differs"), std::string::npos) << other.err;
}

// One writer per folder. While a raven holds the folder
// (this test process, by the same lock), a second sweep and a --resume are
// refused, exit 2, one line naming the folder and the holder's pid, and the
// journal is left as it was.
TEST(SweepRun, ASecondSweepOrAResumeBesideARunningOneIsRefused) {
  const std::string d = Dir(), out = d + "/busy";
  fs::create_directories(out);
  ASSERT_EQ(raven::engine::LockOutputDir(out), "");
  const std::string journal = "a journal another sweep is appending to\n";
  std::ofstream(out + "/runs.journal") << journal;
  const std::string line =
      "raven: error: " + out + " is being written by another raven (pid " + std::to_string(::getpid()) + ")\n";
  for (const char* extra : {"", " --resume"}) {
    const Result r = Sh(Bin() + " sweep " + World() + kGrid + " --out " + out + extra, d);
    EXPECT_EQ(r.code, 2) << extra << ": " << r.err;
    EXPECT_EQ(r.err, line) << extra;
    EXPECT_EQ(Slurp(out + "/runs.journal"), journal) << extra;
    EXPECT_FALSE(fs::exists(out + "/sweep.json")) << extra;
  }
}

// --resume reuses a journaled row only where it is the grid's point: a row
// whose theta_fail (or any coordinate or seed) is not its index's is
// refused with one line naming the row and the column, and runs.csv is not
// written. A sweep's folder is not a run's, nor a run's a sweep's.
TEST(SweepRun, AResumeRefusesAJournalRowThatIsNotItsIndexsPoint) {
  const std::string d = Dir(), out = d + "/s";
  ASSERT_EQ(Sh(Bin() + " sweep " + World() + kGrid + " --out " + out, d).code, 0);
  std::string journal = Slurp(out + "/runs.journal");
  // Row 1's theta_fail_rad (its second field) becomes 3.
  const size_t row = journal.find("\n1,");
  ASSERT_NE(row, std::string::npos) << journal;
  const size_t from = row + 3, to = journal.find(',', from);
  journal.replace(from, to - from, "3");
  std::ofstream(out + "/runs.journal", std::ios::trunc) << journal;
  fs::remove(out + "/runs.csv");
  const Result r = Sh(Bin() + " sweep " + World() + kGrid + " --out " + out + " --resume", d);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("the row of index 1 has theta_fail_rad '3' where the grid has"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out + "/runs.csv"));
  // Kinds: a run does not write into the sweep's folder, a sweep not into a run's.
  const Result run = Sh(Bin() + " run " + World() + " -q --out " + out + " --set duration=0.2", d);
  EXPECT_EQ(run.code, 2) << run.err;
  EXPECT_NE(run.err.find(out + " holds the results of a sweep; a run does not write into it"), std::string::npos)
      << run.err;
  ASSERT_EQ(Sh(Bin() + " run " + World() + " -q --out " + d + "/r --set duration=0.2", d).code, 0);
  const std::string summary = Slurp(d + "/r/summary.json");
  const Result sw = Sh(Bin() + " sweep " + World() + kGrid + " --out " + d + "/r", d);
  EXPECT_EQ(sw.code, 2) << sw.err;
  EXPECT_NE(sw.err.find(d + "/r holds the results of a run; a sweep does not write into it"), std::string::npos)
      << sw.err;
  EXPECT_EQ(Slurp(d + "/r/summary.json"), summary);
  EXPECT_FALSE(fs::exists(d + "/r/sweep.json"));
}

TEST(SweepRun, OneRowReFliesAloneToTheSameRow) {
  const std::string d = Dir();
  ASSERT_EQ(Sh(Bin() + " sweep " + World() + kGrid + " --out " + d + "/s", d).code, 0);
  const Result r = Sh(Bin() + " run " + World() + " --sweep-point " + d + "/s 5 --out " + d + "/p5", d);
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("identical to row 5 of the sweep"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(d + "/p5/timeseries.csv"));
  // The scenario changed since the sweep: refused, the sweep keeps its own copy.
  std::ofstream(d + "/changed.yaml") << Slurp(World()) << "\n# changed\n";
  const Result c = Sh(Bin() + " run " + d + "/changed.yaml --sweep-point " + d + "/s 5", d);
  EXPECT_EQ(c.code, 2);
  EXPECT_EQ(Lines(c.err), 1) << c.err;
  EXPECT_NE(c.err.find("is not the scenario the sweep"), std::string::npos) << c.err;
  const Result o = Sh(Bin() + " run " + World() + " --sweep-point " + d + "/s 99", d);
  EXPECT_EQ(o.code, 2);
  EXPECT_NE(o.err.find("outside 0..7"), std::string::npos) << o.err;
}

TEST(SweepCli, BadInputGetsOneLineAndExitCode2) {
  const std::string d = Dir();
  std::ofstream(d + "/timed.yaml")
      << "formation: {type: circle, vehicles: 2}\nvehicles: [{controller: {type: baseline}}]\n"
         "failures: [{vehicle: q1, rotor: 1, lambda: 0.5, time: 3}]\n";
  std::ofstream(d + "/file") << "x";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {" --theta-fail 1:0:0", "--theta-fail"},
      {" --theta-fail 0:1:0", "--theta-fail"},
      {" --jobs 0", "--jobs"},
      {" --severity 1.5", "--loss"},
      {" --loss 1.5", "--loss: 1.5 is not a loss fraction"},
      {" --combos bi-xx", "--combos"},
      {" --seeds 0", "--seeds"},
      {" --set novalue", "--set"},
      {" --set formation.radius=1,abc", "formation.radius"},
      {" --after-failure -1", "--after-failure"},
      {" --out " + d + "/file/sub", "--out"},
      {" --bogus", "--bogus"},
  };
  for (const auto& [args, field] : cases) {
    const Result r = Sh(Bin() + " sweep " + World() + " --theta-fail 0 -q" + args, d);
    EXPECT_EQ(r.code, 2) << args << "\n" << r.err;
    EXPECT_EQ(Lines(r.err), 1) << args << "\n" << r.err;
    EXPECT_NE(r.err.find(field), std::string::npos) << args << "\n" << r.err;
  }
  const Result t = Sh(Bin() + " sweep " + d + "/timed.yaml --theta-fail 0 -q --out " + d + "/t", d);
  EXPECT_EQ(t.code, 2) << t.err;
  EXPECT_NE(t.err.find("--theta-fail needs the first failure at a phase"), std::string::npos) << t.err;
  const Result m = Sh(Bin() + " sweep " + d + "/missing.yaml -q", d);
  EXPECT_EQ(m.code, 2);
  EXPECT_NE(m.err.find("missing.yaml"), std::string::npos) << m.err;
}

// A scenario the sweep cannot fly is named for what it lacks (before: an
// override of the grid failed first, "failures: expected a list"), in one
// line, and nothing is written.
// The sweep reads its scenario through the loader that
// validate and run use, so a file they refuse (too large, endless) it refuses
// with the same located line, before any folder is made.
TEST(SweepCli, ReadsItsScenarioWithTheLoadersLimits) {
  const std::string d = Dir();
  std::ofstream(d + "/big.yaml") << "name: big\n# " << std::string(2 * kMaxScenarioBytes, 'x') << "\n";
  for (const std::string& f : {d + "/big.yaml", std::string("/dev/zero")}) {
    SCOPED_TRACE(f);
    const Result r = Sh(Bin() + " sweep " + f + " -q --theta-fail 0 --out " + d + "/big", d);
    ExpectOneLineError(r, f + ":1:1: error:", "a scenario file is at most");
    EXPECT_EQ(Sh(Bin() + " validate " + f, d).err, r.err);
  }
  EXPECT_FALSE(fs::exists(d + "/big"));
}

// A grid past the 10 million missions one sweep flies is
// one line before anything is allocated or made (before, a 1e9-mission grid
// allocated 8 GB of indices and left a folder that "already holds a sweep"),
// and a product of axes past any integer does not overflow into a small one.
TEST(SweepCli, AGridTooLargeToFlyIsRefusedBeforeAnythingIsMade) {
  const std::string d = Dir(), w = Src() + "/worlds/circle_pillar.yaml";
  std::string seeds = "1";
  for (int k = 2; k <= 28; ++k) seeds += "," + std::to_string(k);
  Result r = Sh(Bin() + " sweep " + w +
                    " -q --theta-fail -3:3:1000000 --loss 0.1,0.2,0.3,0.4,0.5,0.6,0.7,0.8,0.9 "
                    "--combos all --set seed=" +
                    seeds + " --out " + d + "/huge",
                d);
  ExpectOneLineError(r, "raven: error: grid: 1008000000 missions", "more than the 10000000 one sweep flies");
  EXPECT_FALSE(fs::exists(d + "/huge"));
  std::string axes;  // 2^8 values on each of 8 axes: 2^64 missions
  for (const char* key : {"seed", "duration", "gravity", "name", "camera", "propwash.enabled", "dt", "delay"}) {
    axes += std::string(" --set ") + key + "=";
    for (int k = 1; k <= 256; ++k) axes += (k > 1 ? "," : "") + std::to_string(k);
  }
  r = Sh(Bin() + " sweep " + w + " -q --theta-fail 0" + axes + " --out " + d + "/overflow", d);
  ExpectOneLineError(r, "raven: error: grid: too many missions", "more than the 10000000");
  EXPECT_FALSE(fs::exists(d + "/overflow"));
}

TEST(SweepCli, AWorldWithoutAFormationOrAFailureIsToldSo) {
  const std::string d = Dir();
  for (const std::string& args : {std::string(" --theta-fail 0"), std::string(""), std::string(" --loss 0.5")}) {
    SCOPED_TRACE(args);
    const Result r = Sh(Bin() + " sweep " + Src() + "/worlds/hover.yaml -q --out " + d + "/hover" + args, d);
    ExpectOneLineError(r, Src() + "/worlds/hover.yaml: error: formation:", "this scenario has no formation");
    EXPECT_EQ(r.err.find("expected a list"), std::string::npos) << r.err;
  }
  std::ofstream(d + "/no_failure.yaml") << "formation: {type: circle, vehicles: 2}\n"
                                           "vehicles: [{controller: {type: baseline}}]\n";
  for (const std::string& opt : {std::string("--theta-fail 0"), std::string("--loss 0.5")}) {
    SCOPED_TRACE(opt);
    const Result r = Sh(Bin() + " sweep " + d + "/no_failure.yaml -q " + opt + " --out " + d + "/nf", d);
    ExpectOneLineError(r, d + "/no_failure.yaml: error: failures:", "this scenario has no failure");
    EXPECT_NE(r.err.find(opt.substr(0, opt.find(' '))), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(d + "/hover"));
  EXPECT_FALSE(fs::exists(d + "/nf"));
}

// Before flying, the sweep says what its grid is; an axis not given says what
// the scenario gives it (without --theta-fail: its own failure phase, one mission).
TEST(SweepCli, SaysWhatGridItFliesAndWhatItFliesWithoutThetaFail) {
  const std::string d = Dir();
  const WorldSpec spec = LoadScenario(World());
  ASSERT_FALSE(spec.failures.empty());
  const std::string common = " --after-failure 2 --set formation.omega=0.8 -q --no-plot -j 1";
  const Result own = Sh(Bin() + " sweep " + World() + common + " --out " + d + "/own", d);
  ASSERT_EQ(own.code, 0) << own.err;
  const std::string line = own.out.substr(0, own.out.find('\n'));
  EXPECT_EQ(line.rfind("grid: theta_fail: the scenario's own failure phase", 0), 0u) << own.out;
  EXPECT_NE(line.find("no --theta-fail"), std::string::npos) << line;
  EXPECT_NE(line.find("loss: the scenario's"), std::string::npos) << line;
  EXPECT_NE(line.find("loops: the scenario's own"), std::string::npos) << line;
  EXPECT_NE(line.find("= 1 mission"), std::string::npos) << line;
  double phase = 0;
  const size_t at = line.find("failure phase, ");
  ASSERT_NE(at, std::string::npos) << line;
  ASSERT_EQ(std::sscanf(line.c_str() + at, "failure phase, %lf rad", &phase), 1) << line;
  EXPECT_NEAR(phase, spec.failures[0].phase_rad, 1e-5);  // the phase the scenario file gives
  // ... and flies exactly that: one row.
  const std::string runs = Slurp(d + "/own/runs.csv");
  EXPECT_EQ(Lines(runs), 2) << runs;
  // A grid given: each axis as given, and the count it makes.
  const std::string axes = " --theta-fail 0,1 --combos bi-bo,ai-ao --seeds 2";
  const Result grid = Sh(Bin() + " sweep " + World() + common + axes + " --out " + d + "/grid", d);
  ASSERT_EQ(grid.code, 0) << grid.err;
  const std::string g = grid.out.substr(0, grid.out.find('\n'));
  EXPECT_EQ(g.rfind("grid: theta_fail 2 values", 0), 0u) << g;
  EXPECT_NE(g.find("loops bi-bo, ai-ao"), std::string::npos) << g;
  EXPECT_NE(g.find("2 seeds = 8 missions"), std::string::npos) << g;
  EXPECT_EQ(Lines(Slurp(d + "/grid/runs.csv")), 1 + 8);
}

// The flight the missions of a sweep share before their failure: one flight
// holding the first failure, taken at a phase when it is crossed, is the
// mission with its failure at that phase flown from t = 0, to the last bit
// of its state and row.
TEST(SweepShared, AHeldFailureTakenAtItsPhaseIsTheMissionFlownFromZero) {
  SweepDefinition d;
  d.world_path = World();
  d.world_text = Slurp(World());
  d.theta_rad = ParseThetaList("-3.14159:3.14159:6");
  d.severity = ParseSeverityList("0.5,0.75");
  d.combos = ParseCombos("ai-ao");
  d.sets.push_back(ParseSetAxis("formation.omega=0.8"));
  d.after_failure_s = 2.0;
  for (const long long index : {2LL, 9LL}) {  // theta 2 at 50%, theta 3 at 75%
    SCOPED_TRACE(index);
    const WorldSpec own = PointSpec(d, DecodePoint(d, index));
    // The shared flight: another point's spec (theta 0, loss 50%), the failure held.
    Simulation shared(PointSpec(d, DecodePoint(d, 0)));
    std::vector<double> phases = d.theta_rad;
    int calls = 0;
    shared.hold_first_failure(phases, [&](int k) {
      ++calls;
      if (static_cast<long long>(k) == index % 6) shared.take_first_failure(own.failures[0], own.seed);
    });
    RunOptions ro;
    ro.stop_after_failure_s = d.after_failure_s;
    const RunSummary a = shared.run(ro);
    Simulation alone(own);
    const RunSummary b = alone.run(ro);
    EXPECT_GT(calls, 0);
    ASSERT_FALSE(std::isnan(b.swarm.failure_time_s));
    EXPECT_EQ(a.swarm.failure_time_s, b.swarm.failure_time_s);
    EXPECT_EQ(a.steps, b.steps);
    EXPECT_EQ(a.state_hash, b.state_hash);
    EXPECT_EQ(a.to_json()["events"], b.to_json()["events"]);
    EXPECT_EQ(OutcomeRow(d, index, a, own.seed).fields, OutcomeRow(d, index, b, own.seed).fields);
  }
}

// A controller of the user's flies a combination of its own through the
// library (SweepDefinition::controllers): a law with state (it raises the
// command by a little more at every call) gives the same rows from shared
// flights, where each mission's copy is forked with the flight's, as from
// t = 0, where each mission makes its own; and its rows are its own.
TEST(SweepShared, AUsersControllerFliesItsCombinationAndSharesFlights) {
  const std::string dir = Dir();
  SweepDefinition d;
  d.world_path = World();
  d.world_text = ReadScenarioFile(World());
  d.theta_rad = {-2.06, 0.5, 2.5};
  d.combos = ParseCombos("bi-ao,creep-ao", {"creep"});
  d.after_failure_s = 1.0;
  UserController creep;
  creep.level = ActionLevel::kPosition;
  creep.make = [](int) -> ControllerFn {
    auto calls = std::make_shared<int>(0);
    return [calls](const ControllerInput& in) -> raven::vehicles::Vec4 {
      ++*calls;
      raven::vehicles::Vec4 a = in.command;
      a[2] += 1e-4 * std::min(*calls, 300);
      return a;
    };
  };
  d.controllers["creep"] = creep;
  std::string runs[2];
  for (int share = 0; share < 2; ++share) {
    SweepOptions o;
    o.out_dir = dir + (share ? "/shared" : "/zero");
    o.jobs = 2;
    o.progress = false;
    o.plots = false;
    o.share_prefix = share == 1;
    const SweepResult r = RunSweep(d, o);
    ASSERT_EQ(r.failed, 0) << (r.failures.empty() ? "" : r.failures[0]);
    EXPECT_EQ(r.shared_flights > 0, share == 1);
    runs[share] = Slurp(o.out_dir + "/runs.csv");
    EXPECT_NE(Slurp(o.out_dir + "/sweep.json").find("\"user_controllers\""), std::string::npos);
  }
  EXPECT_EQ(runs[1], runs[0]);
  EXPECT_EQ(Lines(runs[0]), 1 + 6);
  // The law's rows are not the baseline's: column by column, the state hash differs.
  std::stringstream ss(runs[0]);
  std::string line;
  std::getline(ss, line);
  const std::vector<std::string> head = SplitCsvLine(line);
  const size_t h = std::find(head.begin(), head.end(), "state_hash") - head.begin();
  std::vector<std::string> hashes;
  while (std::getline(ss, line)) hashes.push_back(SplitCsvLine(line).at(h));
  for (int k = 0; k < 3; ++k) EXPECT_NE(hashes[k], hashes[k + 3]) << k;
  // Without the controller the sweep does not start, and says why.
  SweepDefinition without = d;
  without.controllers.clear();
  SweepOptions o;
  o.out_dir = dir + "/without";
  o.progress = false;
  o.plots = false;
  try {
    RunSweep(without, o);
    ADD_FAILURE() << "a sweep without its user's controller started";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("a controller of yours"), std::string::npos) << e.what();
  }
}

// The whole sweep with shared flights (the default) and with every mission
// from t = 0 (--no-share-prefix): the same runs.csv byte for byte, on one and
// two workers, over losses, loop pairs, a --set axis, and a duration that
// ends some missions before their phase is crossed.
TEST(SweepShared, SharedFlightsWriteTheRunsOfMissionsFlownFromZero) {
  const std::string d = Dir();
  const std::string grid =
      " --theta-fail -3.14159:3.14159:12 --loss 0.5,0.75 --combos bi-bo,ai-ao --after-failure 2 "
      "--set formation.omega=0.8 --set duration=4,30 -q --no-plot";
  const Result zero = Sh(Bin() + " sweep " + World() + grid + " --no-share-prefix -j 2 --out " + d + "/zero", d);
  ASSERT_EQ(zero.code, 0) << zero.err;
  const std::string runs = Slurp(d + "/zero/runs.csv");
  EXPECT_EQ(Lines(runs), 1 + 96);
  EXPECT_EQ(runs.find(",error,"), std::string::npos);
  EXPECT_NE(Slurp(d + "/zero/summary.json").find("\"shared_flights\": 0"), std::string::npos);
  for (const char* jobs : {"1", "2"}) {
    SCOPED_TRACE(jobs);
    const std::string out = d + "/shared" + jobs;
    const Result r = Sh(Bin() + " sweep " + World() + grid + " -j " + jobs + " --out " + out, d);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(Slurp(out + "/runs.csv"), runs);
    EXPECT_EQ(Slurp(out + "/regions.md"), Slurp(d + "/zero/regions.md"));
    // Four flights shared: the two loop pairs at the two durations.
    EXPECT_NE(Slurp(out + "/summary.json").find("\"shared_flights\": 4"), std::string::npos);
  }
  // Both kinds of row are there: failures that took effect, and missions
  // whose phase the 4 s flight never reached.
  std::stringstream ss(runs);
  std::string line;
  std::getline(ss, line);
  const std::vector<std::string> head = SplitCsvLine(line);
  const size_t ft = std::find(head.begin(), head.end(), "failure_time_s") - head.begin();
  ASSERT_LT(ft, head.size());
  int failed = 0, never = 0;
  while (std::getline(ss, line)) (SplitCsvLine(line)[ft].empty() ? never : failed)++;
  EXPECT_GT(failed, 0);
  EXPECT_GT(never, 0);
}

TEST(SweepMpi, TwoRanksWriteWhatOneThreadWrites) {
  if (std::system("command -v mpirun > /dev/null 2>&1") != 0) GTEST_SKIP() << "mpirun not installed";
#ifndef RAVEN_TEST_HAVE_MPI
  GTEST_SKIP() << "built without MPI";
#else
  const std::string d = Dir();
  ASSERT_EQ(Sh(Bin() + " sweep " + World() + kGrid + " -j 1 --out " + d + "/one", d).code, 0);
  // Open MPI does not free what MPI_Init allocates (in libmpi and in plug-ins
  // it unloads), so LeakSanitizer would fail a sanitizer build's ranks for
  // Open MPI's leaks: leak checking is off for the ranks, ASan's other checks
  // stay on (the variable is ignored by builds without ASan).
  const Result r =
      Sh("mpirun --oversubscribe --allow-run-as-root -x ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 "
         "-np 2 " +
             Bin() + " sweep " + World() + kGrid + " -j 1 --out " + d + "/mpi",
         d);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_EQ(Slurp(d + "/one/runs.csv"), Slurp(d + "/mpi/runs.csv"));
  EXPECT_EQ(Slurp(d + "/one/regions.md"), Slurp(d + "/mpi/regions.md"));
  EXPECT_NE(Slurp(d + "/mpi/summary.json").find("\"ranks\": 2"), std::string::npos);
#endif
}

TEST(SweepRun, AMissionTheWatchdogStopsIsAFailedRowAndTheSweepCarriesOn) {
  const std::string d = Dir();
  // Two values of the scenario's `inject` key (a testing aid): none, and a NaN
  // in q1's force at 3 s. Half the missions fault; the other half must not.
  const Result r = Sh(Bin() + " sweep " + World() +
                          " --theta-fail 0,1.5 --severity 0.5 --combos bi-bo --after-failure 2 "
                          "--set formation.omega=0.8 --set 'inject=[],[{vehicle: q1, time: 3, into: force}]' "
                          "-q --no-plot --out " +
                          d + "/s",
                      d);
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  const std::string runs = Slurp(d + "/s/runs.csv");
  EXPECT_EQ(Lines(runs), 1 + 4);
  int ok = 0, numerical = 0;
  std::stringstream ss(runs);
  std::string line;
  std::getline(ss, line);
  const std::vector<std::string> head = SplitCsvLine(line);
  const size_t st = std::find(head.begin(), head.end(), "status") - head.begin();
  const size_t inj = std::find(head.begin(), head.end(), "set:inject") - head.begin();
  ASSERT_LT(inj, head.size());
  while (std::getline(ss, line)) {
    const std::vector<std::string> f = SplitCsvLine(line);
    if (f[inj] == "[]") {
      EXPECT_EQ(f[st], "ok") << line;
      ++ok;
    } else {
      EXPECT_EQ(f[st], "numerical") << line;
      EXPECT_NE(f[st + 1].find("vehicle q1"), std::string::npos) << f[st + 1];
      EXPECT_NE(f[st + 1].find("seed"), std::string::npos) << f[st + 1];
      // Its partial figures are not results: empty, never numbers that could read as a safe mission.
      for (const char* c : {"failed_vehicle_down", "collisions", "d_min_m", "tracking_error", "departure_radius_m"}) {
        const size_t k = std::find(head.begin(), head.end(), c) - head.begin();
        ASSERT_LT(k, head.size()) << c;
        EXPECT_EQ(f[k], "") << c << ": " << line;
      }
      ++numerical;
    }
  }
  EXPECT_EQ(ok, 2);
  EXPECT_EQ(numerical, 2);
  // The summary lists them, and the regions count them as failed, not as safe.
  EXPECT_NE(r.out.find("2 failed"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("failed mission"), std::string::npos) << r.out;
  EXPECT_NE(Slurp(d + "/s/regions.md").find("(2 failed)"), std::string::npos);
}

// A mission that kills its process (here the testing aid
// `inject: into: abort`, std::abort() at 3 s, as a library's failed assertion
// would) is an error row naming the signal, with its seed, and the sweep
// flies every other mission, exits 1 and says how many aborted; what the
// dying mission wrote to stderr is in its reason, not on the terminal; a
// --resume of the folder completes it; nothing is written outside the folder.
TEST(SweepRun, AMissionThatAbortsItsProcessIsAnErrorRowAndTheSweepFinishes) {
  const std::string d = Dir(), work = d + "/cwd";
  fs::create_directories(work);
  const std::string grid =
      " --theta-fail 0,1.5 --severity 0.5 --combos bi-bo --after-failure 1 "
      "--set formation.omega=0.8 --set 'inject=[],[{vehicle: q1, time: 3, into: abort}]' "
      "-q --no-plot -j 2 --out s";
  const Result r = Sh("cd '" + work + "' && " + Bin() + " sweep " + World() + grid, d);
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  // Nothing but the sweep's folder in the working directory (no core file).
  std::set<std::string> made;
  for (const auto& e : fs::directory_iterator(work)) made.insert(e.path().filename().string());
  EXPECT_EQ(made, std::set<std::string>{"s"});
  const std::string dir = work + "/s";
  std::ifstream def_in(dir + "/sweep.json");
  nlohmann::json j;
  def_in >> j;
  const SweepDefinition def = SweepDefinition::FromJson(j);
  const std::string runs = Slurp(dir + "/runs.csv");
  ASSERT_EQ(Lines(runs), 1 + 4) << runs;
  std::stringstream ss(runs);
  std::string line;
  std::getline(ss, line);
  const std::vector<std::string> head = SplitCsvLine(line);
  auto col = [&](const std::string& n) {
    const size_t k = std::find(head.begin(), head.end(), n) - head.begin();
    EXPECT_LT(k, head.size()) << n;
    return k;
  };
  const size_t st = col("status"), inj = col("set:inject"), idx = col("index"), seed = col("seed");
  int ok = 0, aborted = 0;
  while (std::getline(ss, line)) {
    const std::vector<std::string> f = SplitCsvLine(line);
    ASSERT_EQ(f.size(), head.size()) << line;
    if (f[inj] == "[]") {
      EXPECT_EQ(f[st], "ok") << line;
      ++ok;
      continue;
    }
    ++aborted;
    EXPECT_EQ(f[st], "error") << line;
    EXPECT_EQ(f[st + 1].rfind("mission aborted its process: SIGABRT", 0), 0u) << f[st + 1];
    EXPECT_NE(f[st + 1].find("inject: abort at t = 3"), std::string::npos) << f[st + 1];  // its last line on stderr
    EXPECT_EQ(f[seed], std::to_string(DecodePoint(def, std::stoll(f[idx])).mission_seed)) << line;
  }
  EXPECT_EQ(ok, 2);
  EXPECT_EQ(aborted, 2);
  EXPECT_NE(r.err.find("2 missions aborted their process"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("inject: abort at"), std::string::npos) << r.err;  // not on the terminal
  EXPECT_NE(r.out.find("2 failed"), std::string::npos) << r.out;
  EXPECT_NE(Slurp(dir + "/summary.json").find("\"aborted\": 2"), std::string::npos);
  // The journal holds every row, the aborted ones too. Drop the ok rows from
  // it (as a sweep killed before they were in): --resume flies exactly those,
  // keeps the aborted rows (error rows are not re-flown) and writes the same runs.csv.
  const std::string journal = Slurp(dir + "/runs.journal");
  ASSERT_EQ(Lines(journal), 1 + 4) << journal;
  std::stringstream js(journal);
  std::string kept;
  std::getline(js, line);
  kept += line + "\n";
  while (std::getline(js, line))
    if (line.find("mission aborted its process") != std::string::npos) kept += line + "\n";
  ASSERT_EQ(Lines(kept), 1 + 2);
  fs::remove(dir + "/runs.csv");
  std::ofstream(dir + "/runs.journal", std::ios::trunc) << kept;
  const Result res = Sh("cd '" + work + "' && " + Bin() + " sweep " + World() + grid + " --resume", d);
  EXPECT_EQ(res.code, 1) << res.out << res.err;
  EXPECT_NE(res.out.find("2 flown now, 2 from an earlier run, 2 failed"), std::string::npos) << res.out;
  EXPECT_EQ(Slurp(dir + "/runs.csv"), runs);
  // Once complete, a --resume flies nothing and says the same.
  const Result again = Sh("cd '" + work + "' && " + Bin() + " sweep " + World() + grid + " --resume", d);
  EXPECT_EQ(again.code, 1) << again.err;
  EXPECT_NE(again.out.find("0 flown now, 4 from an earlier run, 2 failed"), std::string::npos) << again.out;
  EXPECT_EQ(Slurp(dir + "/runs.csv"), runs);
}

// Two scenarios that once crashed FCL: a pillar of radius 1e5 m (FCL's EPA
// aborted the process, exit 134) and 64 vehicles on the pillar's 1.5 m circle
// (with collision dynamics an EPA assertion, exit 134; without, FCL's
// 20-line error and exit 1) are refused before anything flies: exit 2, one
// located line naming the field, by run and by a sweep with them on an axis.
TEST(SweepCli, GeometryTheCollisionQueriesCannotMeasureIsRefusedBeforeFlying) {
  const std::string d = Dir();
  const std::string big = WriteIn(d, "big_pillar.yaml",
                                  Slurp(Src() + "/worlds/hover.yaml") +
                                      "obstacles:\n  - {type: pillar, position: [0, 0, 0], "
                                      "radius: 1e5, height: 3}\n");
  const Result p = Sh(Bin() + " run " + big + " --set duration=0.5 --out " + d + "/p", d);
  ExpectOneLineError(p, big + ":", "error: obstacles.0.radius: pillar 'pillar0' of radius 100000 m");
  for (const char* dyn : {"true", "false"}) {
    SCOPED_TRACE(dyn);
    const std::string sets = std::string(" --set formation.vehicles=64 --set collisions.dynamics=") + dyn;
    const Result r = Sh(Bin() + " run " + World() + sets + " --set duration=0.5 --out " + d + "/r", d);
    ExpectOneLineError(r, "--set formation.vehicles: error: formation.vehicles: 64 vehicles on a 1.5 m circle",
                       "start inside one another");
    EXPECT_FALSE(fs::exists(d + "/r/timeseries.csv"));
  }
  const Result s = Sh(Bin() + " sweep " + World() +
                          " --theta-fail 0 --after-failure 1 -q --no-plot "
                          "--set formation.vehicles=4,64 --set collisions.dynamics=true --out " +
                          d + "/s",
                      d);
  ExpectOneLineError(s, "--set formation.vehicles: error: formation.vehicles: 64 vehicles", "inside one another");
  EXPECT_FALSE(fs::exists(d + "/s/runs.journal"));
}
