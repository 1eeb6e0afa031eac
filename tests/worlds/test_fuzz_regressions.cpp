// Every input the scenario fuzzer (tests/fuzz) crashed on, kept under
// tests/fuzz/regressions/, replayed through the same check with the
// ordinary build: each must now be a clean ScenarioError (or parse).
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include <gtest/gtest.h>

#include "tests/fuzz/scenario_input.h"

namespace {

TEST(FuzzRegressions, EveryCrashTheFuzzerFoundIsFixed) {
  const std::filesystem::path dir = std::filesystem::path(RAVEN_SOURCE_ROOT) / "tests/fuzz/regressions";
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.is_regular_file()) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  ASSERT_FALSE(files.empty()) << dir;
  for (const auto& f : files) {
    std::ifstream in(f, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string data = ss.str();
    EXPECT_EQ(raven::fuzz::ScenarioOneInput(reinterpret_cast<const uint8_t*>(data.data()), data.size()), "") << f;
  }
}

TEST(FuzzRegressions, AnOverrideWithANulIsOneReadableLine) {
  // The first finding: "--set (\0\0\0posif = v[" cut the message at the NUL.
  try {
    raven::worlds::ParseScenario("vehicles:\n  - {}\n", "w.yaml", {std::string("(\0\0\0posif = v[", 14)});
    FAIL() << "accepted";
  } catch (const raven::worlds::ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()), "--set (\\x00\\x00\\x00posif = v[: error: control character in the override");
  }
}

TEST(FuzzRegressions, ALongOverrideKeyKeepsTheErrorInTheMessage) {
  // The second finding: a 400-character override cut the message before ": error: ".
  const std::string key(500, 'k');
  try {
    raven::worlds::ParseScenario("vehicles:\n  - {}\n", "w.yaml", {key + "=1"});
    FAIL() << "accepted";
  } catch (const raven::worlds::ScenarioError& e) {
    EXPECT_EQ(raven::fuzz::CheckMessage(e.what()), "");
    EXPECT_NE(std::string(e.what()).find(": error: " + key.substr(0, 50)), std::string::npos) << e.what();
  }
}

}  // namespace
