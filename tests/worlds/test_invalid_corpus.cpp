// The real `raven` binary over the invalid-scenario corpus (tests/worlds/
// invalid/*.yaml, each naming on its first line, "# expect: TEXT", what its
// error must say) and over the files generated here that should not be
// committed (empty, a folder, binary garbage, 50 MB). Every one must give
// exit code 2 and one line, or a short list of lines, each of the form
// "FILE:LINE:COL: error: ...", the first naming the field.
#include <sys/wait.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/run_raven.h"

namespace {

using namespace raven::testing_cli;

std::string Dir() { return raven::testing_cli::TestDir("raven_corpus"); }
Result Raven(const std::string& args) { return raven::testing_cli::RunIn(args, Dir()); }

namespace fs = std::filesystem;

std::string CorpusDir() { return Src() + "/tests/worlds/invalid"; }

std::string RegexEscape(const std::string& s) {
  static const std::regex special(R"([.^$|()\[\]{}*+?\\])");
  return std::regex_replace(s, special, R"(\$&)");
}

// Empty if `r` is a proper rejection of `file` whose first line contains `expect`.
std::string Check(const Result& r, const std::string& file, const std::string& expect) {
  if (r.code != 2) return "exit code " + std::to_string(r.code) + ", not 2: " + r.err;
  if (r.err.empty() || r.err.back() != '\n') return "no newline-terminated message: [" + r.err + "]";
  const std::regex line("^" + RegexEscape(file) + ":[0-9]+:[0-9]+: error: .+$");
  std::vector<std::string> lines;
  std::stringstream ss(r.err);
  for (std::string l; std::getline(ss, l);) lines.push_back(l);
  if (lines.size() > 5) return std::to_string(lines.size()) + " lines (at most 5): " + r.err;
  for (const auto& l : lines)
    if (!std::regex_match(l, line)) return "not FILE:LINE:COL: error: ...: [" + l + "]";
  if (lines.front().find(expect) == std::string::npos) return "does not say '" + expect + "': " + r.err;
  return "";
}

std::string Expectation(const std::string& path) {
  std::ifstream in(path);
  std::string first;
  std::getline(in, first);
  const std::string tag = "# expect: ";
  return first.rfind(tag, 0) == 0 ? first.substr(tag.size()) : "";
}

std::vector<std::string> CorpusFiles() {
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(CorpusDir()))
    if (e.path().extension() == ".yaml") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  return files;
}

// A file's category: its name up to the first '_' (syntax_unclosed_list.yaml: syntax).
std::string Category(const std::string& path) {
  const std::string name = fs::path(path).filename().string();
  return name.substr(0, name.find('_'));
}

const std::vector<std::string> kCategories = {"syntax", "top",           "comment",  "type",      "unknown",
                                              "range",  "nonfinite",     "dangling", "duplicate", "missing",
                                              "null",   "contradictory", "fuzz"};

TEST(InvalidCorpus, HasAtLeastAHundredFilesAllInAKnownCategory) {
  const std::vector<std::string> files = CorpusFiles();
  EXPECT_GE(files.size(), 100u) << CorpusDir();
  for (const auto& f : files)
    EXPECT_NE(std::find(kCategories.begin(), kCategories.end(), Category(f)), kCategories.end()) << f;
  std::printf("invalid corpus: %zu committed files\n", files.size());
}

class CorpusCategory : public testing::TestWithParam<std::string> {};

// `raven validate` on every file of the category, and `raven run` on the
// first (run shares validate's loader; the process start dominates the cost).
TEST_P(CorpusCategory, EveryFileIsRejectedWithOneLocatedLine) {
  const std::string out = Dir() + "/out";
  int files = 0, passed = 0;
  for (const auto& f : CorpusFiles()) {
    if (Category(f) != GetParam()) continue;
    const std::string expect = Expectation(f);
    ASSERT_FALSE(expect.empty()) << f << ": first line must be '# expect: TEXT'";
    const std::string v = Check(Raven("validate " + f), f, expect);
    EXPECT_EQ(v, "") << "validate " << f;
    bool ok = v.empty();
    if (files == 0) {
      fs::remove_all(out);
      const std::string r = Check(Raven("run " + f + " -q --out " + out), f, expect);
      const bool wrote = fs::exists(out + "/summary.json") || fs::exists(out + "/timeseries.csv");
      EXPECT_EQ(r, "") << "run " << f;
      EXPECT_FALSE(wrote) << f;
      ok = ok && r.empty() && !wrote;
    }
    ++files;
    passed += ok;
  }
  // The figure RELIABILITY.md quotes (a category may be empty: "fuzz" until the fuzzer finds something).
  std::printf("invalid corpus, %s: %d of %d files rejected as specified\n", GetParam().c_str(), passed, files);
}

INSTANTIATE_TEST_SUITE_P(InvalidCorpus, CorpusCategory, testing::ValuesIn(kCategories),
                         [](const testing::TestParamInfo<std::string>& i) { return i.param; });

// The positive control: the checks that reject the corpus accept every
// built-in world.
TEST(InvalidCorpus, EveryBuiltInWorldValidates) {
  int worlds = 0;
  for (const auto& e : fs::directory_iterator(Src() + "/worlds")) {
    if (e.path().extension() != ".yaml") continue;
    ++worlds;
    const Result r = Raven("validate " + e.path().string());
    EXPECT_EQ(r.code, 0) << e.path() << ": " << r.err;
  }
  EXPECT_GE(worlds, 5);
}

TEST(InvalidCorpus, EmptyFile) {
  const std::string f = Dir() + "/empty.yaml";
  std::ofstream(f).close();
  EXPECT_EQ(Check(Raven("validate " + f), f, "vehicles: at least one vehicle"), "");
}

TEST(InvalidCorpus, AFolder) {
  const std::string f = Dir() + "/a_folder.yaml";
  fs::create_directories(f);
  EXPECT_EQ(Check(Raven("validate " + f), f, "is a folder"), "");
  EXPECT_EQ(Check(Raven("run " + f + " -q --out " + Dir() + "/o"), f, "is a folder"), "");
}

TEST(InvalidCorpus, MissingFile) {
  const std::string f = Dir() + "/no_such_file.yaml";
  EXPECT_EQ(Check(Raven("validate " + f), f, "cannot open"), "");
}

TEST(InvalidCorpus, BinaryGarbage) {
  const std::string f = Dir() + "/garbage.yaml";
  {
    std::ofstream out(f, std::ios::binary);
    uint32_t x = 12345;  // a fixed pseudo-random byte stream
    for (int i = 0; i < 4096; ++i) {
      x = x * 1664525u + 1013904223u;
      out.put(static_cast<char>(x >> 24));
    }
  }
  EXPECT_EQ(Check(Raven("validate " + f), f, "binary data"), "");
}

TEST(InvalidCorpus, NulInsideAValidScenario) {
  const std::string f = Dir() + "/nul.yaml";
  {
    std::ofstream out(f, std::ios::binary);
    out << "duration: 1\nvehicles:\n  - position: [0, 0, 1]";
    out.put('\0');
    out << "\n";
  }
  const Result r = Raven("validate " + f);
  EXPECT_EQ(Check(r, f, "binary data (byte 0x00)"), "");
  EXPECT_NE(r.err.find(f + ":3:24:"), std::string::npos) << r.err;  // where the NUL is
}

TEST(InvalidCorpus, FiftyMegabytes) {
  const std::string f = Dir() + "/huge.yaml";
  {
    std::ofstream out(f, std::ios::binary);
    out << "vehicles:\n  - position: [0, 0, 1]\n";
    const std::string comment = "# " + std::string(1022, 'x') + "\n";
    for (int i = 0; i < 50 * 1024; ++i) out << comment;
  }
  ASSERT_GE(fs::file_size(f), 50u * 1024 * 1024);
  EXPECT_EQ(Check(Raven("validate " + f), f, "bytes; a scenario file is at most"), "");
  fs::remove(f);
}

TEST(InvalidCorpus, DeepNestingGenerated) {
  // Deeper than the committed file: 100000 open brackets (200 kB).
  const std::string f = Dir() + "/deep.yaml";
  std::ofstream(f) << "duration: " << std::string(100000, '[') << "\n";
  EXPECT_EQ(Check(Raven("validate " + f), f, "invalid YAML"), "");
}

}  // namespace
