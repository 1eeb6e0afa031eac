// The real `raven` binary's command line: a mistyped command or
// option gets its nearest names, output files must be named for their format,
// `raven f16` with no option runs the thesis's tables, and a build tree finds
// its data in the source tree.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/run_raven.h"

namespace {

namespace fs = std::filesystem;
using namespace raven::testing_cli;

std::string Dir() { return TestDir("raven_cli_usage"); }
Result RunRaven(const std::string& args) { return RunIn(args, Dir()); }

const char* kWorld = "duration: 0.5\nvehicles:\n  - position: [0, 0, 1]\n";

TEST(CliUsage, MistypedCommandsAndOptionsGetTheirNearestNames) {
  const std::string w = WriteIn(Dir(), "w.yaml", kWorld);
  const std::string out = Dir() + "/flown";
  struct Case {
    std::string args, says;
  };
  const std::vector<Case> cases = {
      {"compre " + w, "raven: error: unknown command 'compre'; did you mean 'compare'?"},
      {"rnu " + w, "raven: error: unknown command 'rnu'; did you mean 'run'?"},
      {"run " + w + " --seeed 3 --out " + out,
       "raven: error: unknown option '--seeed' for 'raven run'; did you mean '--seed'?"},
      {"run " + w + " --seeed=3 --out " + out, "did you mean '--seed'?"},
      {"run " + w + " -q --rendr v.mp4 --out " + out, "did you mean '--render'?"},
      {"compare " + w + " --iner baseline --out " + out,
       "unknown option '--iner' for 'raven compare'; did you mean '--inner'?"},
      {"sweep " + w + " --theta 0 --out " + out, "did you mean '--theta-fail'?"},
      {"sweep " + w + " --seedz 2 --out " + out, "did you mean '--seeds' or '--seed'?"},
      {"f16 --dealy 0.08 --out " + out, "unknown option '--dealy' for 'raven f16'; did you mean '--delay'?"},
      {"margin f16 --controler tdr --out " + out, "did you mean '--controller'?"},
      {"--verison", "unknown option '--verison' for 'raven'; did you mean '--version'?"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE("raven " + c.args);
    const Result r = RunRaven(c.args);
    ExpectOneLineError(r, "raven: error:", c.says);
  }
  EXPECT_FALSE(fs::exists(out));  // nothing was flown
  // Nothing near: the known names, or the command's help.
  ExpectOneLineError(RunRaven("flyy " + w), "raven: error: unknown command 'flyy'", "(known: run, validate");
  const Result far = RunRaven("run " + w + " --bogus --out " + out);
  ExpectOneLineError(far, "raven: error: unknown option '--bogus' for 'raven run'", "(see raven run --help)");
  EXPECT_EQ(far.err.find("did you mean"), std::string::npos) << far.err;
}

TEST(CliUsage, OutputFilesNamedForAnotherFormatAreRefused) {
  const std::string w = WriteIn(Dir(), "w.yaml", kWorld);
  const std::string d = Dir();
  struct Case {
    std::string args, file, says;
  };
  const std::vector<Case> cases = {
      {"render " + w + " --out " + d + "/x.avi", "x.avi", "raven: error: --out: '" + d + "/x.avi': the video is MP4"},
      {"render " + w + " --out " + d + "/x", "x", "so the name must end in .mp4 (e.g. '" + d + "/x.mp4')"},
      {"run " + w + " -q --render " + d + "/x.gif --out " + d + "/run", "x.gif",
       "raven: error: --render: '" + d + "/x.gif'"},
      {"compare " + w + " -q --inner baseline --render " + d + "/x.mkv --out " + d + "/cmp", "x.mkv",
       "so the name must end in .mp4"},
      {"bench --quick --only physics --out " + d + "/b.txt", "b.txt",
       "raven: error: --out: '" + d + "/b.txt': the figures are written as JSON"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE("raven " + c.args);
    ExpectOneLineError(RunRaven(c.args), "raven: error:", c.says);
    EXPECT_FALSE(fs::exists(d + "/" + c.file));
  }
  EXPECT_FALSE(fs::exists(d + "/x.mp4"));
  EXPECT_FALSE(fs::exists(d + "/run"));  // refused before anything is flown
  EXPECT_FALSE(fs::exists(d + "/cmp"));
  // Any case of the right extension is the right extension.
  const Result ok =
      RunRaven("run " + w + " -q --set duration=0.1 --render " + d + "/v.MP4 --size 64x48 --out " + d + "/ok");
  EXPECT_EQ(ok.code, 0) << ok.err;
  EXPECT_TRUE(fs::exists(d + "/v.MP4"));
}

// Without --delay, --design or --motivation: the tables at the thesis's
// delays (80 ms, table 4.2; 250 ms, table 4.3), each as --delay gives it.
TEST(CliUsage, F16WithNoOptionRunsTheThesisTables) {
  const std::string d = Dir();
  const Result r = RunRaven("f16 --out " + d + "/both");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_EQ(r.out.find("nothing to do"), std::string::npos);
  EXPECT_NE(r.out.find("tau = 80 ms"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("tau = 250 ms"), std::string::npos) << r.out;
  for (const char* delay : {"0.08", "0.25"}) {
    const std::string one = d + "/one_" + delay;
    ASSERT_EQ(RunRaven("f16 --delay " + std::string(delay) + " --out " + one).code, 0) << delay;
    for (const auto& e : fs::directory_iterator(one)) {
      const std::string name = e.path().filename().string();
      if (name == ".raven.lock") continue;  // the folder's lock holds the writer's pid
      ASSERT_TRUE(fs::exists(d + "/both/" + name)) << name;
      EXPECT_EQ(Slurp(d + "/both/" + name), Slurp(e.path().string())) << name;
    }
  }
  // One tuned file is for one delay.
  ExpectOneLineError(RunRaven("f16 --tuned " + d + "/x.json --out " + d + "/t"),
                     "raven f16: error: --tuned:", "give --delay");
}

// --design alone prints the design, no error after it, and flies no table.
TEST(CliUsage, F16DesignPrintsTheDesignAndNothingElse) {
  const std::string out = Dir() + "/design";
  const Result r = RunRaven("f16 --design --out " + out);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_NE(r.out.find("K_x (Raven)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("A_m eigenvalues"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("| law |"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out + "/table_tau080.md"));
}

// The build tree's raven finds the source tree's data (raven-data-dir.txt
// beside it), RAVEN_DATA_DIR before that, and says which in --version.
TEST(CliUsage, TheBuildTreeReadsTheSourceTreesData) {
  const Result v = RunIn("--version", Dir(), "env -u RAVEN_DATA_DIR");
  EXPECT_EQ(v.code, 0) << v.err;
  EXPECT_NE(v.out.find("data: " + Src() + " (build tree)"), std::string::npos) << v.out;
  const Result r = RunIn("f16 --delay 0.08 --out " + Dir() + "/f16", Dir(), "env -u RAVEN_DATA_DIR");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("parameters from " + Src() + "/worlds/experiments/f16/tuned/tau080.json"), std::string::npos)
      << r.out;
  // RAVEN_DATA_DIR first; one that is not a data folder is an error, not a reason to look elsewhere.
  const Result e = RunIn("--version", Dir(), "RAVEN_DATA_DIR='" + Dir() + "'");
  EXPECT_NE(e.out.find("data: none: RAVEN_DATA_DIR=" + Dir() + " is not a Raven data folder"), std::string::npos)
      << e.out;
  ExpectOneLineError(RunIn("f16 --delay 0.08 --out " + Dir() + "/f16_bad", Dir(), "RAVEN_DATA_DIR='" + Dir() + "'"),
                     "raven f16: error: RAVEN_DATA_DIR=", "is not a Raven data folder");
}

// The command tables and `--help` agree. The reference's (docs/REFERENCE.md):
// every option a row names is one its command takes, and every option of
// the mission commands (run, validate, compare, sweep, design, render, plot)
// is named in its row, an option counted once whichever of its names (-q,
// --quiet) the row gives; the analysis commands' rows name their main
// options and point to their documents for the rest. The README's short
// table lists every command `raven --help` lists, and no other.
TEST(CliUsage, TheCommandTablesMatchTheHelp) {
  const Result top = RunRaven("--help");
  ASSERT_EQ(top.code, 0) << top.err;
  std::set<std::string> commands;
  {
    std::istringstream lines(top.out.substr(top.out.find("Subcommands:")));
    const std::regex sub(R"(^  ([a-z0-9]+)\s)");
    for (std::string l; std::getline(lines, l);) {
      std::smatch m;
      if (std::regex_search(l, m, sub)) commands.insert(m[1]);
    }
  }
  ASSERT_GE(commands.size(), 12u) << top.out;
  {
    const std::string readme = Slurp(Src() + "/README.md");
    const size_t at = readme.find("## The `raven` command");
    ASSERT_NE(at, std::string::npos);
    std::istringstream lines(readme.substr(at, readme.find("\n## ", at + 1) - at));
    std::set<std::string> listed;
    const std::regex row(R"(^\| `raven ([a-z0-9]+)`)");
    for (std::string l; std::getline(lines, l);) {
      std::smatch m;
      if (std::regex_search(l, m, row)) listed.insert(m[1]);
    }
    EXPECT_EQ(listed, commands);
  }
  const std::string readme = Slurp(Src() + "/docs/REFERENCE.md");
  const size_t at = readme.find("## The `raven` command");
  ASSERT_NE(at, std::string::npos);
  const size_t end = readme.find("\n\n", readme.find("| command |", at) + 1);
  std::istringstream table(readme.substr(at, end - at));
  const std::regex cmd_re(R"(^\| `raven ([a-z0-9]+))"), opt_re(R"((^|[^\w-])(--[a-z][a-z0-9-]*|-[a-zA-Z])\b)");
  std::map<std::string, std::set<std::string>> doc;
  for (std::string line; std::getline(table, line);) {
    std::smatch m;
    if (!std::regex_search(line, m, cmd_re)) continue;
    const std::string cell = line.substr(0, line.find("` |"));
    std::set<std::string>& opts = doc[m[1]];
    for (auto it = std::sregex_iterator(cell.begin(), cell.end(), opt_re); it != std::sregex_iterator(); ++it)
      opts.insert((*it)[2]);
  }
  for (const std::string& c : commands) EXPECT_TRUE(doc.count(c)) << "no row for raven " << c;
  const std::set<std::string> mission = {"run", "validate", "compare", "sweep", "design", "render", "plot"};
  for (const auto& [cmd, opts] : doc) {
    SCOPED_TRACE(cmd);
    const Result h = RunRaven(cmd + " --help");
    ASSERT_EQ(h.code, 0) << h.err;
    // Each option line of the help: "  -q,--quiet   ...", "  --out TEXT  ...".
    std::vector<std::set<std::string>> groups;
    std::set<std::string> known;
    std::istringstream lines(h.out);
    for (std::string l; std::getline(lines, l);) {
      std::smatch m;
      if (!std::regex_search(l, m, std::regex(R"(^  (-[-a-zA-Z0-9,]+))"))) continue;
      std::set<std::string> g;
      std::stringstream names(m[1].str());
      for (std::string n; std::getline(names, n, ',');)
        if (!n.empty() && n != "-h" && n != "--help") g.insert(n);
      if (g.empty()) continue;
      known.insert(g.begin(), g.end());
      groups.push_back(g);
    }
    for (const std::string& o : opts)
      EXPECT_TRUE(known.count(o)) << "the README names " << o << ", which raven " << cmd << " does not take";
    if (!mission.count(cmd)) continue;
    for (const auto& g : groups) {
      bool named = false;
      for (const std::string& n : g) named = named || opts.count(n);
      EXPECT_TRUE(named) << "raven " << cmd << " takes " << *g.rbegin() << ", which its README row does not name";
    }
  }
}

}  // namespace
