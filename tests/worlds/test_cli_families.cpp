// Families of command-line mistakes, each checked over every instance the
// `raven` binary has: every numeric option of every command, every command
// that writes an output, every fallback a command takes. The instances come
// from the binary itself (`raven --help`, `raven CMD --help`), so a new
// option or command is either covered or fails here until it is added to
// the table beside its test.
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/run_raven.h"

namespace {

using namespace raven::testing_cli;

std::string Dir() { return TestDir("raven_families"); }
// Every case runs under `timeout`: a value taken by mistake would start the
// work it configures, and that must end as a failure, not hang the suite.
Result Raven(const std::string& args) { return Sh("timeout 120 '" + Bin() + "' " + args, Dir()); }

std::vector<std::string> Commands() {
  const Result r = Raven("--help");
  std::vector<std::string> names;
  bool in = false;
  std::istringstream lines(r.out);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("Subcommands:", 0) == 0) {
      in = true;
      continue;
    }
    std::smatch m;
    static const std::regex kName("^  ([a-z0-9]+)( .*)?$");
    if (in && std::regex_match(line, m, kName)) names.push_back(m[1]);
  }
  return names;
}

// The options of `command` that take a value, with the type CLI11 shows
// (FLOAT, INT, UINT, TEXT, ...), by their long name.
std::map<std::string, std::string> ValueOptions(const std::string& command) {
  const Result r = Raven(command + " --help");
  std::map<std::string, std::string> options;
  std::istringstream lines(r.out);
  static const std::regex kOption("^  (?:-[A-Za-z],)?(--[a-z0-9-]+)(?:,-[-A-Za-z0-9]+)* ([A-Z]+)\\b.*$");
  for (std::string line; std::getline(lines, line);) {
    std::smatch m;
    if (std::regex_match(line, m, kOption)) options[m[1]] = m[2];
  }
  return options;
}

bool Numeric(const std::string& type) { return type == "FLOAT" || type == "INT" || type == "UINT"; }

// One numeric option: the command line it is given to (everything else on
// it valid; the value is appended), and which of -1 and 0 it refuses besides
// the values every numeric option refuses.
struct NumericCase {
  std::string command, option, line;
  std::vector<std::string> also_invalid;
};

// Options that hold numbers as text (a seed past a double's precision, a
// list): not found by their type, so named here and checked to exist.
const std::set<std::pair<std::string, std::string>> kNumbersAsText = {
    {"run", "--seed"},         {"compare", "--seed"}, {"render", "--seed"},    {"sweep", "--seed"},
    {"sweep", "--theta-fail"}, {"sweep", "--loss"},   {"margin", "--designs"}, {"df", "--gammas"},
};

std::vector<NumericCase> NumericCases(const std::string& out) {
  const std::string w = "'" + Src() + "/worlds/hover.yaml'", pillar = "'" + Src() + "/worlds/circle_pillar.yaml'";
  const std::string run = "run " + w + " -q --out " + out + "/r --render " + out + "/r/v.mp4 ";
  const std::string render = "render " + w + " --out " + out + "/v.mp4 ";
  const std::string sweep = "sweep " + pillar + " -q --no-plot --out " + out + "/s ";
  const std::string margin = "margin f16 --controller mrac --out " + out + "/m ";
  const std::string world_margin = "margin " + w + " --controller mrac --out " + out + "/m ";
  const std::string df = "df --no-sim --out " + out + "/df ";
  const std::string f16 = "f16 --out " + out + "/f ";
  const std::vector<std::string> neg{"-1"}, both{"-1", "0"};
  return {
      {"run", "--render-from", run + "--render-from ", neg},
      {"run", "--seed", run + "--seed ", neg},
      {"compare", "--seed", "compare " + w + " -q --inner baseline --out " + out + "/c --seed ", neg},
      {"design", "--vehicle", "design " + w + " --vehicle ", neg},
      {"render", "--fps", render + "--fps ", both},
      {"render", "--from", render + "--from ", neg},
      {"render", "--trail", render + "--trail ", neg},
      {"render", "--msaa", render + "--msaa ", neg},
      {"render", "--seed", render + "--seed ", neg},
      {"sweep", "--seeds", sweep + "--theta-fail 0 --seeds ", both},
      {"sweep", "--jobs", sweep + "--theta-fail 0 --jobs ", both},
      {"sweep", "--after-failure", sweep + "--theta-fail 0 --after-failure ", both},
      {"sweep", "--seed", sweep + "--theta-fail 0 --seed ", neg},
      {"sweep", "--theta-fail", sweep + "--theta-fail ", {}},
      {"sweep", "--loss", sweep + "--theta-fail 0 --loss ", neg},
      {"bench", "--reps", "bench --quick --only physics --out " + out + "/b.json --reps ", both},
      {"f16", "--delay", f16 + "--delay ", neg},
      {"f16", "--budget", f16 + "--delay 0.08 --tune --budget ", both},
      {"f16", "--dt", f16 + "--delay 0 --dt ", both},
      {"f16", "--duration", f16 + "--delay 0.08 --duration ", both},
      {"margin", "--design-delay", margin + "--design-delay ", neg},
      {"margin", "--tolerance", margin + "--tolerance ", both},
      {"margin", "--max-delay", margin + "--max-delay ", both},
      {"margin", "--omega-bound", margin + "--candidates --omega-bound ", neg},
      {"margin", "--omega-f-bound", margin + "--candidates --omega-f-bound ", neg},
      {"margin", "--omega-margin", margin + "--candidates --omega-margin ", both},
      {"margin", "--budget", margin + "--candidates --budget ", neg},
      {"margin", "--tau-goal", margin + "--candidates --tau-goal ", both},
      {"margin", "--designs", margin + "--candidates --designs ", both},
      {"margin", "--duration", world_margin + "--duration ", both},
      {"margin", "--bound", world_margin + "--bound ", both},
      {"margin", "--window", world_margin + "--window ", both},
      {"margin", "--floor", world_margin + "--floor ", neg},
      {"df", "--am", df + "--am ", {"0", "1"}},
      {"df", "--gamma", df + "--gamma ", both},
      {"df", "--sigma", df + "--sigma ", both},
      {"df", "--gammas", df + "--gammas ", both},
      {"gains", "--lambda-bar", "gains f16 --lambda-bar ", both},
      {"gains", "--r-max", "gains f16 --r-max ", both},
      {"gains", "--gamma0", "gains f16 --gamma0 ", neg},
      {"view", "--rate", "view " + out + " --out " + out + "/view --rate ", both},
      {"view", "--port", "view " + out + " --out " + out + "/view --port ", neg},
  };
}

// Family: every numeric option of every command is validated. Each is given
// nan, inf, 1e308 and abc, and -1 and 0 where its range leaves them out:
// exactly one line on stderr naming the option, exit 2, nothing written.
TEST(Families, EveryNumericOptionOfEveryCommandIsValidated) {
  const std::string out = Dir() + "/out";
  const std::vector<NumericCase> cases = NumericCases(out);
  // The table is every numeric option the binary has, and no other.
  std::set<std::pair<std::string, std::string>> listed, found;
  for (const NumericCase& c : cases) listed.insert({c.command, c.option});
  const std::vector<std::string> commands = Commands();
  ASSERT_GE(commands.size(), 10u) << "raven --help lists its commands";
  for (const std::string& cmd : commands)
    for (const auto& [option, type] : ValueOptions(cmd)) {
      if (Numeric(type)) {
        found.insert({cmd, option});
        EXPECT_TRUE(listed.count({cmd, option}))
            << "raven " << cmd << " " << option << " (" << type << ") takes a number: add it to NumericCases";
      }
      if (kNumbersAsText.count({cmd, option})) found.insert({cmd, option});
    }
  for (const auto& text : kNumbersAsText)
    EXPECT_TRUE(found.count(text)) << "raven " << text.first << " has no " << text.second << " any more";
  for (const auto& c : listed)
    EXPECT_TRUE(found.count(c)) << "raven " << c.first << " " << c.second << " is not a numeric option";

  int n = 0;
  std::map<std::string, int> per_command;
  for (const NumericCase& c : cases) {
    std::vector<std::string> values{"nan", "inf", "1e308", "abc"};
    values.insert(values.end(), c.also_invalid.begin(), c.also_invalid.end());
    for (const std::string& v : values) {
      SCOPED_TRACE("raven " + c.line + v);
      std::filesystem::remove_all(out);
      std::filesystem::create_directories(out);  // view reads it; nothing may appear in it
      const Result r = Raven(c.line + v);
      EXPECT_EQ(r.code, 2) << r.err;
      EXPECT_EQ(Lines(r.err), 1) << r.err;
      EXPECT_NE(r.err.find(c.option), std::string::npos) << r.err;
      EXPECT_TRUE(std::filesystem::is_empty(out)) << "written: " << std::filesystem::directory_iterator(out)->path();
      ++n;
      ++per_command[c.command];
    }
  }
  std::printf("numeric options: %zu options of %zu commands, %d cases\n", cases.size(), per_command.size(), n);
}

// The options that name what a command writes.
bool OutputOption(const std::string& option) {
  return option == "--out" || option == "--render" || option == "--frames-dir";
}

// Every entry under `dir`, recursively, as relative paths.
std::set<std::string> Tree(const std::string& dir) {
  std::set<std::string> entries;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    entries.insert(std::filesystem::relative(e.path(), dir).string());
  return entries;
}

// One output option: the command line (valid but for the output, whose
// place is '@'; where the command has a second output, that one can be
// written), and the file name under the folder when it names a file (a
// video, a JSON).
struct OutputCase {
  std::string command, option, line, file;
};

// Family: every command checks that it can write its outputs before it
// works. Each output option of every command is given a path under a
// regular file (which no one can create, root included) and one in /proc:
// one line on stderr, a non-zero exit, nothing on stdout (no flight, no
// figure, no progress) and nothing created anywhere in the test's folder.
TEST(Families, EveryCommandChecksItCanWriteItsOutputsBeforeItWorks) {
  const std::string dir = Dir(), w = "'" + Src() + "/worlds/hover.yaml'";
  const std::string pillar = "'" + Src() + "/worlds/circle_pillar.yaml'";
  const std::string flown = dir + "/flown";  // a run for plot and view to read
  ASSERT_EQ(Raven("run " + w + " -q --set duration=0.2 --out " + flown).code, 0);
  const std::string ok = dir + "/ok";  // a folder that can be written, for the other outputs of a command line
  const std::vector<OutputCase> cases = {
      {"run", "--out", "run " + w + " -q --out @", ""},
      {"run", "--out", "run " + w + " -q --out @ --render " + ok + "/r/v.mp4", ""},
      {"run", "--render", "run " + w + " -q --out " + ok + "/r --render @", "/v.mp4"},
      {"compare", "--out", "compare " + w + " -q --inner baseline --out @", ""},
      {"compare", "--out", "compare " + w + " -q --inner baseline --out @ --render " + ok + "/v.mp4", ""},
      {"compare", "--render", "compare " + w + " -q --inner baseline --out " + ok + "/c --render @", "/v.mp4"},
      {"sweep", "--out", "sweep " + pillar + " --theta-fail 0 -q --no-plot --out @", ""},
      {"render", "--out", "render " + w + " --out @", "/v.mp4"},
      {"render", "--out", "render " + w + " --out @ --frames-dir " + ok + "/frames", "/v.mp4"},
      {"render", "--frames-dir", "render " + w + " --out " + ok + "/v.mp4 --frames-dir @", ""},
      {"plot", "--out", "plot " + flown + " --out @", ""},
      {"view", "--out", "view " + flown + " --out @", ""},
      {"margin", "--out", "margin f16 --controller mrac --out @", ""},
      {"df", "--out", "df --no-sim --out @", ""},
      {"f16", "--out", "f16 --delay 0.08 --out @", ""},
      {"bench", "--out", "bench --quick --only physics --out @", "/b.json"},
  };
  std::set<std::pair<std::string, std::string>> listed, found;
  for (const OutputCase& c : cases) listed.insert({c.command, c.option});
  for (const std::string& cmd : Commands())
    for (const auto& [option, type] : ValueOptions(cmd))
      if (OutputOption(option)) {
        found.insert({cmd, option});
        EXPECT_TRUE(listed.count({cmd, option})) << "raven " << cmd << " " << option << ": add it to the cases";
      }
  for (const auto& c : listed) EXPECT_TRUE(found.count(c)) << "raven " << c.first << " has no " << c.second;

  const std::string file = WriteIn(dir, "a_file", "not a folder\n");
  const std::set<std::string> before = Tree(dir);
  int n = 0;
  for (const OutputCase& c : cases)
    for (const std::string& bad : {file + "/sub", std::string("/proc/raven_families")}) {
      std::string line = c.line;
      line.replace(line.find('@'), 1, bad + c.file);
      SCOPED_TRACE("raven " + line);
      const Result r = Raven(line);
      EXPECT_NE(r.code, 0);
      EXPECT_NE(r.code, 124) << "timed out: it worked first";
      EXPECT_EQ(Lines(r.err), 1) << r.err;
      EXPECT_NE(r.err.find(bad), std::string::npos) << r.err;
      EXPECT_EQ(r.out, "") << "printed before refusing";
      std::set<std::string> after = Tree(dir);
      after.erase("out.txt");
      after.erase("err.txt");
      std::set<std::string> expected = before;
      expected.erase("out.txt");
      expected.erase("err.txt");
      EXPECT_EQ(after, expected) << "created or removed something";
      EXPECT_EQ(Slurp(file), "not a folder\n");
      std::filesystem::remove_all(ok);  // a failure here is reported once, not again by every later case
      ++n;
    }
  std::printf("outputs: %zu output options of %zu commands, %zu command lines, %d cases\n", listed.size(),
              std::set<std::string>([&] {
                std::set<std::string> c;
                for (const auto& l : listed) c.insert(l.first);
                return c;
              }())
                  .size(),
              cases.size(), n);
}

// The text of every file under `dir`, one after another.
std::string AllText(const std::string& dir) {
  std::string all;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    if (e.is_regular_file()) all += Slurp(e.path().string());
  return all;
}

// Family: every fallback a command takes is taken when it should be, and
// does what it says. (The disk cache's, RAVEN_CACHE_DIR then
// XDG_CACHE_HOME then HOME then none, a folder that cannot be made, a
// damaged entry, are DiskCache.*; the data folder's, RAVEN_DATA_DIR then
// an installed share/raven then the build tree, is
// CliUsage.TheBuildTreeReadsTheSourceTreesData; a run plotted without its
// scenario file is PlotCli.ARunPlottedFromAnotherFolderKeepsItsRoomAndPillar.)
TEST(Families, EveryFallbackIsTakenWhenItShouldBeAndDoesWhatItSays) {
  namespace fs = std::filesystem;
  const std::string dir = Dir();
  int n = 0;
  auto in = [&](const std::string& cwd, const std::string& args) {
    fs::create_directories(cwd);
    return Sh("cd '" + cwd + "' && timeout 300 '" + Bin() + "' " + args, dir);
  };

  // 1. A world named by a bare name is the built-in world of that name,
  //    unless a file of that name is in the folder.
  {
    const std::string cwd = dir + "/names";
    const Result builtin = in(cwd, "validate hover");
    EXPECT_EQ(builtin.code, 0) << builtin.err;
    EXPECT_NE(builtin.out.find(Src() + "/worlds/hover.yaml"), std::string::npos) << builtin.out;
    WriteIn(cwd, "hover", "duration: [1]\n");
    const Result local = in(cwd, "validate hover");
    EXPECT_EQ(local.code, 2);
    EXPECT_EQ(local.err.rfind("hover:1:", 0), 0u) << local.err;
    const Result none = in(cwd, "validate no_such_world");
    EXPECT_EQ(none.code, 2);
    EXPECT_NE(none.err.find("no_such_world:1:1: error:"), std::string::npos) << none.err;
    n += 3;
  }

  // 2. Without --out, each command writes where its help says: run into
  //    out/<stem>, compare into out/<stem>_compare, plot into RUN/plots,
  //    view into DIR/view; nothing else is created.
  {
    const std::string cwd = dir + "/defaults";
    ASSERT_EQ(in(cwd, "run hover -q --set duration=0.2").code, 0);
    EXPECT_TRUE(fs::is_regular_file(cwd + "/out/hover/summary.json"));
    ASSERT_EQ(in(cwd, "compare hover -q --inner baseline --set duration=0.2").code, 0);
    EXPECT_TRUE(fs::is_regular_file(cwd + "/out/hover_compare/compare.csv"));
    const Result plot = in(cwd, "plot out/hover");
    if (plot.code == 2 && plot.err.find("gnuplot not found") != std::string::npos) {
      std::printf("gnuplot is missing: raven plot's default folder not checked\n");
    } else {
      EXPECT_EQ(plot.code, 0) << plot.err;
      EXPECT_TRUE(fs::is_directory(cwd + "/out/hover/plots"));
      ++n;
    }
    const Result view = in(cwd, "view out/hover");
    EXPECT_EQ(view.code, 0) << view.err;
    EXPECT_TRUE(fs::is_regular_file(cwd + "/out/hover/view/index.html"));
    std::set<std::string> top;
    for (const auto& e : fs::directory_iterator(cwd + "/out")) top.insert(e.path().filename().string());
    EXPECT_EQ(top, (std::set<std::string>{"hover", "hover_compare"}));
    n += 3;
  }

  // 3. A run's scenario: its file while it is the one flown, else the text
  //    its summary keeps, else (neither) the default room, said in one line
  //    (`raven view`, whose page then lists it too).
  {
    const std::string cwd = dir + "/recorded";
    std::string text = Slurp(Src() + "/worlds/hover.yaml");
    const size_t at = text.find("size: [8, 8, 4]");
    ASSERT_NE(at, std::string::npos);
    fs::create_directories(cwd);
    WriteIn(cwd, "w.yaml", text);
    ASSERT_EQ(in(cwd, "run w.yaml -q --set duration=0.2 --out run").code, 0);
    ASSERT_EQ(in(cwd, "view run --out v1").code, 0);
    EXPECT_NE(AllText(cwd + "/v1").find("\"room\":[8.0,8.0,4.0]"), std::string::npos);
    text.replace(at, 15, "size: [6, 6, 4]");
    WriteIn(cwd, "w.yaml", text);  // edited after the flight: the summary's text is the run's
    const Result edited = in(cwd, "view run --out v2");
    EXPECT_EQ(edited.code, 0) << edited.err;
    EXPECT_EQ(edited.err, "");
    EXPECT_NE(AllText(cwd + "/v2").find("\"room\":[8.0,8.0,4.0]"), std::string::npos);
    EXPECT_EQ(AllText(cwd + "/v2").find("\"room\":[6.0,6.0,4.0]"), std::string::npos);
    fs::remove(cwd + "/w.yaml");
    std::string summary = Slurp(cwd + "/run/summary.json");
    const size_t t = summary.find("\"scenario_text\": \"");
    ASSERT_NE(t, std::string::npos);
    summary.insert(t + 18, "vehicles: [\\n");  // the recorded text no longer parses
    WriteIn(cwd + "/run", "summary.json", summary);
    const Result lost = in(cwd, "view run --out v3");  // the page is written and lists the problem; exit 2
    EXPECT_EQ(lost.code, 2) << lost.err;
    EXPECT_EQ(Lines(lost.err), 1) << lost.err;
    EXPECT_NE(lost.err.find("does not parse"), std::string::npos) << lost.err;
    EXPECT_NE(lost.err.find("is drawn in the default room"), std::string::npos) << lost.err;
    EXPECT_TRUE(fs::is_regular_file(cwd + "/v3/index.html"));
    n += 3;
  }

  // 4. An F-16 tuned file without a law's entry: that law flies with its
  //    default parameters, one warning line says so, and every other law's
  //    row is the full file's.
  {
    const std::string cwd = dir + "/f16";
    fs::create_directories(cwd);
    std::string tuned = Slurp(Src() + "/worlds/experiments/f16/tuned/tau080.json");
    const size_t from = tuned.find("\"MRAC\": {"), to = tuned.find("}", from);
    ASSERT_NE(from, std::string::npos);
    tuned.erase(from, tuned.find("\"", to) - from);  // the entry and its comma
    const std::string partial = WriteIn(cwd, "partial.json", tuned);
    const Result full = in(cwd, "f16 --delay 0.08 --out full");
    ASSERT_EQ(full.code, 0) << full.err;
    const Result part = in(cwd, "f16 --delay 0.08 --tuned partial.json --out part");
    ASSERT_EQ(part.code, 0) << part.err;
    EXPECT_EQ(part.err, "warning: MRAC not in partial.json; using defaults\n");
    auto rows = [](const std::string& table) {
      std::map<std::string, std::string> by_law;
      std::istringstream lines(table);
      for (std::string l; std::getline(lines, l);)
        if (l.rfind("| ", 0) == 0) by_law[l.substr(2, l.find(' ', 2) - 2)] = l;
      return by_law;
    };
    const auto a = rows(Slurp(cwd + "/full/table_tau080.md")), b = rows(Slurp(cwd + "/part/table_tau080.md"));
    ASSERT_TRUE(a.count("MRAC") && b.count("MRAC"));
    EXPECT_NE(a.at("MRAC"), b.at("MRAC")) << "MRAC flew the tuned parameters";
    size_t same = 0;
    for (const auto& [law, row] : a)
      if (law != "MRAC" && law != "law" && b.count(law)) {
        EXPECT_EQ(row, b.at(law)) << law;
        ++same;
      }
    EXPECT_GE(same, 5u);
    n += 1;
  }
  std::printf("fallbacks: %d cases\n", n);
}

// Family: every file raven reads back is checked as strictly as a scenario.
// Each damage of a run's timeseries.csv (read by `plot` and `view`) and of
// an F-16 tuned-parameter file (read by `f16 --tuned` and `margin --tuned`)
// is one line on stderr naming the file, a non-zero exit, and no figure or
// table written. (A damaged summary.json: Reproduce.* for `run`, the view's
// BadFolders in tests/view; runs.csv and the journal: SweepRun.*.)
TEST(Families, EveryFileReadBackIsCheckedAsStrictlyAsAScenario) {
  namespace fs = std::filesystem;
  const std::string dir = Dir(), good = dir + "/good";
  ASSERT_EQ(Raven("run '" + Src() + "/worlds/hover.yaml' -q --set duration=0.3 --out " + good).code, 0);
  const std::string csv = Slurp(good + "/timeseries.csv");
  const size_t header_end = csv.find('\n'), row1_end = csv.find('\n', header_end + 1);
  const size_t row2_end = csv.find('\n', row1_end + 1), row3_end = csv.find('\n', row2_end + 1);
  ASSERT_NE(row3_end, std::string::npos);
  const std::string head = csv.substr(0, header_end + 1), rest = csv.substr(row3_end + 1);
  const std::string r1 = csv.substr(header_end + 1, row1_end - header_end);
  const std::string r2 = csv.substr(row1_end + 1, row2_end - row1_end);
  const std::string r3 = csv.substr(row2_end + 1, row3_end - row2_end);
  auto with_t = [](const std::string& row, const std::string& t) { return t + row.substr(row.find(',')); };
  auto with_x = [](const std::string& row, const std::string& x) {
    const size_t a = row.find(','), b = row.find(',', a + 1);
    return row.substr(0, a + 1) + x + row.substr(b);
  };
  const std::vector<std::pair<std::string, std::string>> series = {
      {"cut in a row", csv.substr(0, row2_end + 1) + r3.substr(0, r3.size() / 2)},
      {"no t column", "time" + csv.substr(1)},
      {"t not a number", head + r1 + with_t(r2, "nan") + r3 + rest},
      {"t going back", head + r1 + r2 + with_t(r3, "0") + rest},
      {"a word for a number", head + r1 + with_x(r2, "abc") + r3 + rest},
      {"a field more", head + r1 + r2.substr(0, r2.size() - 1) + ",1\n" + r3 + rest},
      {"a 2 MB line", head + r1 + std::string(2 << 20, '1') + "\n" + r2 + r3 + rest},
      {"empty", ""},
  };
  int n = 0;
  for (const auto& [what, text] : series)
    for (const char* command : {"plot", "view"}) {
      SCOPED_TRACE(std::string(command) + " of a time series: " + what);
      const std::string run = dir + "/ts";
      fs::remove_all(run);
      fs::copy(good, run);
      fs::remove(run + "/.raven.lock");
      WriteIn(run, "timeseries.csv", text);
      const Result r = Raven(std::string(command) + " " + run + " --out " + run + "/figures");
      EXPECT_NE(r.code, 0);
      EXPECT_EQ(Lines(r.err), 1) << r.err;
      EXPECT_NE(r.err.find(run + "/timeseries.csv"), std::string::npos) << r.err;
      // No figure: the folder was made (and locked) when --out was checked,
      // before the time series was read; view's page lists the problem.
      if (std::string(command) == "plot" && fs::exists(run + "/figures")) {
        for (const auto& e : fs::directory_iterator(run + "/figures"))
          EXPECT_EQ(e.path().filename().string()[0], '.') << "written: " << e.path();
      }
      ++n;
    }

  const std::string tuned = Slurp(Src() + "/worlds/experiments/f16/tuned/tau080.json");
  const size_t g = tuned.find("\"gamma_Lambda\": ");
  ASSERT_NE(g, std::string::npos);
  const size_t g_end = tuned.find_first_of(",\n", g);
  auto gamma = [&](const std::string& v) { return tuned.substr(0, g + 16) + v + tuned.substr(g_end); };
  const size_t laws = tuned.find("\"laws\": {") + 9;
  auto law = [&](const std::string& entry) { return tuned.substr(0, laws) + entry + "," + tuned.substr(laws); };
  const std::vector<std::pair<std::string, std::string>> files = {
      {"cut short", tuned.substr(0, tuned.size() / 2)},
      {"a NaN", gamma("NaN")},
      {"a word for a number", gamma("\"nan\"")},
      {"a number past a double", gamma("1e999")},
      {"a negative gain", gamma("-5")},
      {"no laws", "{\"delay\": 0.08}"},
      {"a list", "[1, 2]"},
      {"an unknown law", law("\"XYZ\": {}")},
      {"an unknown parameter", law("\"Baseline\": {\"bogus\": 1}")},
      {"a law that is not an object", law("\"Baseline\": [1]")},
      {"2 MB", tuned.substr(0, tuned.size() - 2) + ", \"pad\": \"" + std::string(2 << 20, 'x') + "\"}\n"},
  };
  for (const auto& [what, text] : files)
    for (const char* c : {"f16 --delay 0.08", "margin f16 --controller mrac"}) {
      const std::string command = c;
      SCOPED_TRACE(command + " of a tuned file: " + what);
      const std::string file = WriteIn(dir, "tuned.json", text), out = dir + "/tuned_out";
      fs::remove_all(out);
      const Result r = Raven(command + " --tuned " + file + " --out " + out);
      EXPECT_EQ(r.code, 2) << r.err;
      EXPECT_EQ(Lines(r.err), 1) << r.err;
      EXPECT_NE(r.err.find(file), std::string::npos) << r.err;
      EXPECT_FALSE(fs::exists(out)) << "written before the file was read";
      ++n;
    }
  // A run's summary.json in place of the real one: larger than any summary
  // can be (a sparse file, so the test writes nothing), a FIFO (an open
  // that would wait for a writer forever), not an object. plot draws the
  // time series without it and says why in one warning; view writes its
  // page listing the problem and exits 2; neither blocks or reads it whole.
  const std::vector<std::string> summaries = {"too large", "a FIFO", "a list"};
  int ns = 0;
  for (const std::string& what : summaries)
    for (const char* command : {"plot", "view"}) {
      SCOPED_TRACE(std::string(command) + " of a summary.json: " + what);
      const std::string run = dir + "/sum";
      fs::remove_all(run);
      fs::copy(good, run);
      fs::remove(run + "/.raven.lock");
      const std::string summary = run + "/summary.json";
      fs::remove(summary);
      if (what == "too large") {
        WriteIn(run, "summary.json", "{}");
        fs::resize_file(summary, (size_t{64} << 20) + 1);
      } else if (what == "a FIFO") {
        ASSERT_EQ(::mkfifo(summary.c_str(), 0600), 0);
      } else {
        WriteIn(run, "summary.json", "[1, 2]");
      }
      const Result r = Raven(std::string(command) + " " + run + " --out " + run + "/out");
      EXPECT_NE(r.code, 124) << "blocked on " << summary;
      EXPECT_EQ(r.code, std::string(command) == "plot" ? 0 : 2) << r.err;
      EXPECT_EQ(Lines(r.err), 1) << r.err;
      EXPECT_NE(r.err.find(summary), std::string::npos) << r.err;
      EXPECT_NE(r.err.find(what == "too large" ? "bytes, more than"
                           : what == "a FIFO"  ? "not a regular file"
                                               : "not a JSON object"),
                std::string::npos)
          << r.err;
      ++ns;
    }
  std::printf(
      "files read back: %zu damaged time series x 2 readers, %zu damaged tuned files x 2 readers, %zu damaged "
      "summaries x 2 readers: %d cases\n",
      series.size(), files.size(), summaries.size(), n + ns);
}

}  // namespace

namespace {

// How a planted link at one name raven writes is made.
enum class Link { kSymlinkToFile, kDanglingSymlink, kHardLink, kSymlinkToFolder };

// Family: every file and folder raven writes is safe against links of
// every kind. Each command is run once into a fresh folder to list what
// it writes (every file and folder under its output; the lock and kind
// files, which item 18 of RELIABILITY.md covers, left out); then, for each
// name, a fresh output folder gets a link at that name alone (a file's
// name: a symbolic link to a file of the test's, a dangling one into a
// folder of the test's, a hard link to a file of the test's; a folder's
// name: a symbolic link to a folder of the test's) and the command runs
// again. Whatever it does, what the links point to is unchanged and the
// dangling link's target never appears; when it succeeds, the name is no
// longer a link; when it refuses, it says so in one line.
TEST(Families, EveryFileAndFolderRavenWritesIsSafeAgainstLinks) {
  namespace fs = std::filesystem;
  const std::string dir = Dir() + "/links", w = "'" + Src() + "/worlds/hover.yaml'";
  const std::string pillar = "'" + Src() + "/worlds/circle_pillar.yaml'";
  fs::remove_all(dir);
  fs::create_directories(dir + "/victim_dir");
  const std::string flown = dir + "/flown";
  ASSERT_EQ(Raven("run " + w + " -q --set duration=0.2 --out " + flown).code, 0);
  const std::string victim = WriteIn(dir, "victim.txt", "the test's own file\n");
  WriteIn(dir + "/victim_dir", "keep.txt", "kept\n");
  const std::string dangling_target = dir + "/victim_dir/created_through_a_link";
  // '@' is the output folder.
  const std::vector<std::string> lines = {
      "run " + w + " -q --set duration=0.2 --out @",
      "compare " + w + " -q --set duration=0.2 --inner baseline --out @",
      "sweep " + pillar + " --theta-fail 0 --set duration=3 --after-failure 0.5 -q --out @",
      "plot " + flown + " --out @",
      "view " + flown + " --out @",
      "render " + w + " --set duration=0.1 --size 64x48 -q --out @/v.mp4 --frames-dir @/frames",
      "f16 --delay 0.08 --out @",
      "df --no-sim --out @",
  };
  int cases = 0, names = 0;
  for (const std::string& line : lines) {
    auto at = [&](const std::string& root) {
      std::string l = line;
      for (size_t p; (p = l.find('@')) != std::string::npos;) l.replace(p, 1, root);
      return l;
    };
    const std::string first = dir + "/first";
    fs::remove_all(first);
    const Result r0 = Raven(at(first));
    ASSERT_EQ(r0.code, 0) << line << ": " << r0.err;
    std::vector<std::pair<std::string, bool>> written;  // name, is a folder
    for (const std::string& e : Tree(first)) {
      const std::string leaf = fs::path(e).filename().string();
      if (leaf == ".raven.lock" || leaf == ".raven-kind" ||
          (leaf.size() > 5 && leaf.substr(leaf.size() - 5) == ".lock"))
        continue;
      written.push_back({e, fs::is_directory(first + "/" + e)});
    }
    names += static_cast<int>(written.size());
    for (const auto& [name, folder] : written) {
      const std::vector<Link> kinds =
          folder ? std::vector<Link>{Link::kSymlinkToFolder}
                 : std::vector<Link>{Link::kSymlinkToFile, Link::kDanglingSymlink, Link::kHardLink};
      for (const Link k : kinds) {
        const std::string root = dir + "/case";
        fs::remove_all(root);
        const fs::path p = fs::path(root) / name;
        fs::create_directories(p.parent_path());
        if (k == Link::kSymlinkToFile) fs::create_symlink(victim, p);
        if (k == Link::kDanglingSymlink) fs::create_symlink(dangling_target, p);
        if (k == Link::kHardLink) fs::create_hard_link(victim, p);
        if (k == Link::kSymlinkToFolder) fs::create_directory_symlink(dir + "/victim_dir", p);
        SCOPED_TRACE(line + ": a link at " + name + " (kind " + std::to_string(static_cast<int>(k)) + ")");
        const Result r = Raven(at(root));
        EXPECT_NE(r.code, 124) << "timed out";
        EXPECT_TRUE(Slurp(victim) == "the test's own file\n") << "written through the link";
        EXPECT_TRUE(Tree(dir + "/victim_dir") == std::set<std::string>{"keep.txt"}) << "written into the linked folder";
        EXPECT_FALSE(fs::exists(fs::symlink_status(dangling_target))) << "created through the dangling link";
        // The next case starts from the test's own files again.
        WriteIn(dir, "victim.txt", "the test's own file\n");
        for (const std::string& e : Tree(dir + "/victim_dir"))
          if (e != "keep.txt") fs::remove_all(dir + "/victim_dir/" + e);
        if (r.code == 0) {
          if (k != Link::kHardLink) {
            EXPECT_FALSE(fs::is_symlink(p)) << "the link is still there";
          }
        } else {
          EXPECT_EQ(Lines(r.err), 1) << r.err;
          EXPECT_NE(r.err.find("link"), std::string::npos) << r.err;
        }
        ++cases;
      }
    }
  }
  EXPECT_GT(names, 40);
  std::printf("links: %zu commands, %d names they write, %d cases\n", lines.size(), names, cases);
}

}  // namespace
