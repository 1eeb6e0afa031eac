// Every summary.json records the build, the scenario's content hash and
// text, the seed, the overrides and the command line; `raven run
// summary.json` runs it again and checks the state hash.
#include "worlds/sim/reproduce.h"

#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "worlds/sim/simulation.h"
#include "tests/support/run_raven.h"

namespace raven::worlds {
namespace {

using namespace raven::testing_cli;

std::string Dir() { return raven::testing_cli::TestDir("raven_repro"); }
Result Raven(const std::string& args, const std::string& dir) { return raven::testing_cli::RunIn(args, dir); }

const char* kWorld =
    "duration: 1\nnoise: {position: 0.002}\nvehicles:\n  - {position: [0, 0, 1], controller: {type: cmrac}}\n"
    "failures:\n  - {rotor: 2, lambda: 0.6, time: 0.2}\n";

TEST(Reproduce, SummaryRecordsWhatMadeTheRun) {
  const std::string d = Dir();
  std::ofstream(d + "/w.yaml") << kWorld;
  const Result r = Raven("run " + d + "/w.yaml -q --seed 5 --set duration=0.4 --out " + d + "/a", d);
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream in(d + "/a/summary.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["seed"], 5);
  EXPECT_EQ(j["scenario_text"], kWorld);
  EXPECT_EQ(j["scenario_hash"], ContentHash(kWorld));
  EXPECT_EQ(j["overrides"], nlohmann::json::array({"duration=0.4"}));
  EXPECT_EQ(j["build"], BuildHash());
  EXPECT_EQ(j["status"], "ok");
  ASSERT_TRUE(j["command"].is_array());
  EXPECT_NE(j["command"].dump().find("--seed\",\"5\""), std::string::npos) << j["command"].dump();
}

TEST(Reproduce, RunFromTheSummaryAloneGivesTheSameStateHash) {
  const std::string d = Dir();
  std::ofstream(d + "/w.yaml") << kWorld;
  ASSERT_EQ(Raven("run " + d + "/w.yaml -q --seed 5 --set duration=0.4 --out " + d + "/a", d).code, 0);
  std::filesystem::remove(d + "/w.yaml");  // the summary alone
  const Result r = Raven("run " + d + "/a/summary.json -q --out " + d + "/b", d);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("reproduced " + d + "/a/summary.json: same state hash"), std::string::npos) << r.out;
  std::ifstream ia(d + "/a/summary.json"), ib(d + "/b/summary.json");
  const nlohmann::json a = nlohmann::json::parse(ia), b = nlohmann::json::parse(ib);
  EXPECT_EQ(a["state_hash"], b["state_hash"]);
  EXPECT_EQ(a["steps"], 400);
  EXPECT_EQ(b["steps"], 400);
  EXPECT_EQ(a["scenario_hash"], b["scenario_hash"]);
  EXPECT_EQ(a["seed"], b["seed"]);
  EXPECT_EQ(a["overrides"], b["overrides"]);
}

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

TEST(Reproduce, AChangedSummaryIsNotReproducedAndSaysSo) {
  const std::string d = Dir();
  std::ofstream(d + "/w.yaml") << kWorld;
  ASSERT_EQ(Raven("run " + d + "/w.yaml -q --set duration=0.3 --out " + d + "/a", d).code, 0);
  nlohmann::json j = ReadJson(d + "/a/summary.json");
  j["seed"] = 6;  // other noise draws: another trajectory
  std::ofstream(d + "/edited.json") << j.dump(2);
  const Result r = Raven("run " + d + "/edited.json -q --out " + d + "/b", d);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("not reproduced"), std::string::npos) << r.err;
}

// The run being reproduced lives in its folder; a
// reproduction into that folder would replace (and, killed, lose) the
// recorded summary. It is refused before anything is removed or flown.
TEST(Reproduce, AReproductionIntoTheSummarysOwnFolderIsRefusedAndTheSummaryKept) {
  const std::string d = Dir();
  std::ofstream(d + "/w.yaml") << kWorld;
  ASSERT_EQ(Raven("run " + d + "/w.yaml -q --set duration=0.3 --out " + d + "/a", d).code, 0);
  const std::string summary = Slurp(d + "/a/summary.json"), series = Slurp(d + "/a/timeseries.csv");
  ASSERT_FALSE(summary.empty());
  // The same folder however it is spelled: as given, relative, with a trailing slash.
  for (const std::string& cmd :
       std::vector<std::string>{"run " + d + "/a/summary.json -q --out " + d + "/a", "run a/summary.json -q --out ./a/",
                                "run summary.json -q --out ."}) {
    SCOPED_TRACE(cmd);
    const std::string in = cmd.find("run summary.json") == 0 ? d + "/a" : d;  // where the command runs
    const Result r = Sh("cd '" + in + "' && '" + Bin() + "' " + cmd, d);
    ExpectOneLineError(r, "raven: error: --out:", "the run being reproduced");
    EXPECT_NE(r.err.find("give another --out"), std::string::npos) << r.err;
    EXPECT_EQ(Slurp(d + "/a/summary.json"), summary);
    EXPECT_EQ(Slurp(d + "/a/timeseries.csv"), series);
  }
  // Another folder is fine, and reproduces.
  const Result ok = Raven("run " + d + "/a/summary.json -q --out " + d + "/a/again", d);
  EXPECT_EQ(ok.code, 0) << ok.err;
  EXPECT_NE(ok.out.find("reproduced"), std::string::npos) << ok.out;
}

// A summary whose scenario text was edited (a comment
// only) is not the run it reports: a located line, exit 2, nothing flown.
TEST(Reproduce, AnEditedScenarioTextIsRefusedAgainstItsRecordedHash) {
  const std::string d = Dir();
  std::ofstream(d + "/w.yaml") << kWorld;
  ASSERT_EQ(Raven("run " + d + "/w.yaml -q --set duration=0.3 --out " + d + "/a", d).code, 0);
  nlohmann::json j = ReadJson(d + "/a/summary.json");
  const std::string recorded_hash = j["scenario_hash"];
  j["scenario_text"] = "# only a comment\n" + j["scenario_text"].get<std::string>();
  std::ofstream(d + "/edited.json") << j.dump(2);
  const Result r = Raven("run " + d + "/edited.json -q --out " + d + "/b", d);
  ExpectOneLineError(r, d + "/edited.json:",
                     "error: scenario_text: its content hash is " + ContentHash(j["scenario_text"].get<std::string>()));
  EXPECT_NE(r.err.find("scenario_hash '" + recorded_hash + "'"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(d + "/b"));
  // A summary without the hash cannot be checked: it is not one raven run wrote.
  j.erase("scenario_hash");
  std::ofstream(d + "/nohash.json") << j.dump(2);
  ExpectOneLineError(Raven("run " + d + "/nohash.json -q --out " + d + "/b", d),
                     d + "/nohash.json:1:1: error: scenario_hash:", "missing");
  EXPECT_FALSE(std::filesystem::exists(d + "/b"));
}

TEST(Reproduce, NotASummaryIsABadInputLine) {
  const std::string d = Dir();
  std::ofstream(d + "/bad.json") << "{\"seed\": 1,\n \"scenario_text\": 3}";
  const Result r = Raven("run " + d + "/bad.json -q --out " + d + "/b", d);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err.rfind(d + "/bad.json:1:1: error: scenario_text:", 0), 0u) << r.err;
  std::ofstream(d + "/broken.json") << "{\"seed\": 1,\n \"scenario_text\": ";
  const Result r2 = Raven("run " + d + "/broken.json -q --out " + d + "/b", d);
  EXPECT_EQ(r2.code, 2);
  EXPECT_EQ(r2.err.rfind(d + "/broken.json:2:", 0), 0u) << r2.err;
}

}  // namespace
}  // namespace raven::worlds

namespace raven::worlds {
namespace {

// The family: every field of a summary that describes the run, edited
// alone, is caught by `raven run SUMMARY`: a located error (the scenario's
// text or its hash, a bad override or seed), or "not reproduced" (the state
// hash, or the first field of the new summary that differs). The fields
// left out name the invocation and the machine, not the run (wall_s,
// realtime_factor, command, build), or are names the summary gives it that
// the reproduction carries over (scenario: the file's stem; source: its
// path).
TEST(Reproduce, EveryFieldThatDescribesTheRunIsCompared) {
  const std::string d = Dir();
  std::ofstream(d + "/f.yaml") << "duration: 0.6\nformation: {type: circle, vehicles: 2, radius: 1.5, start: 0.1}\n"
                                  "vehicles:\n  - {controller: {type: mrac}}\n"
                                  "failures:\n  - {vehicle: q1, rotor: 2, lambda: 0.5, time: 0.3}\n";
  ASSERT_EQ(Raven("run " + d + "/f.yaml -q --out " + d + "/a", d).code, 0);
  const nlohmann::json j = ReadJson(d + "/a/summary.json");
  const nlohmann::json flat = j.flatten();
  const std::vector<std::string> not_the_run = {"/wall_s", "/realtime_factor", "/command",
                                                "/build",  "/scenario",        "/source"};
  int cases = 0;
  for (auto it = flat.begin(); it != flat.end(); ++it) {
    const std::string& ptr = it.key();
    const std::string top = ptr.substr(0, ptr.find('/', 1));
    if (std::find(not_the_run.begin(), not_the_run.end(), top) != not_the_run.end()) continue;
    nlohmann::json edited = flat;
    const nlohmann::json& v = it.value();
    if (v.is_boolean())
      edited[ptr] = !v.get<bool>();
    else if (v.is_number())
      edited[ptr] = v.get<double>() * 1.5 + 1.0;
    else if (v.is_string())
      edited[ptr] = v.get<std::string>() + (top == "/overrides" ? "0" : "x");
    else if (v.is_null())
      edited[ptr] = 1.0;
    else if (v.is_array())  // an empty list (no overrides, no events)
      edited[ptr] = top == "/overrides" ? nlohmann::json::array({"duration=0.5"}) : nlohmann::json::array({1});
    else
      continue;
    ++cases;
    SCOPED_TRACE(ptr);
    std::ofstream(d + "/edited.json") << edited.unflatten().dump(1);
    std::filesystem::remove_all(d + "/b");
    const Result r = Raven("run " + d + "/edited.json -q --out " + d + "/b", d);
    EXPECT_NE(r.code, 0) << r.out;
    EXPECT_TRUE(r.err.find("not reproduced") != std::string::npos || r.err.find("error:") != std::string::npos)
        << r.err;
    EXPECT_EQ(r.out.find("reproduced " + d + "/edited.json"), std::string::npos) << r.out;
  }
  EXPECT_GT(cases, 60);  // the run's figures, per vehicle and for the swarm, and its events
  std::printf("reproduction family: %d fields edited, each caught\n", cases);
}

}  // namespace
}  // namespace raven::worlds
