// One fuzz input through the scenario parser and validator, shared by the
// libFuzzer target (fuzz_scenario.cpp) and the regression test that replays
// every input the fuzzer ever crashed on (tests/worlds/test_fuzz_regressions.cpp).
//
// The input is a scenario's text; when its last line contains '=', it is
// also parsed as the rest of the text with that line as a --set override.
// Anything but a ScenarioError escaping, and any error message not of the
// form "fuzz.yaml:LINE:COL: error: ..." or "--set KEY: error: ..." on one
// line, is a finding: the returned string says what (empty: fine).
#pragma once

#include <cstddef>
#include <cstdint>
#include <regex>
#include <string>

#include "worlds/scenario/scenario.h"

namespace raven::fuzz {

inline std::string CheckMessage(const std::string& msg) {
  static const std::regex kFile(R"(^fuzz\.yaml:[0-9]+:[0-9]+: error: .+$)");
  static const std::regex kSet(R"(^--set [^\n]*: error: .+$)");
  if (msg.find('\n') != std::string::npos || !(std::regex_match(msg, kFile) || std::regex_match(msg, kSet)))
    return "malformed error message: [" + msg + "]";
  return "";
}

inline std::string ScenarioOneInput(const uint8_t* data, size_t size) {
  if (size > worlds::kMaxScenarioBytes) return "";
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    worlds::ParseScenario(text, "fuzz.yaml");
  } catch (const worlds::ScenarioError& e) {
    if (std::string bad = CheckMessage(e.what()); !bad.empty()) return bad;
  }
  const size_t nl = text.rfind('\n');
  if (nl != std::string::npos && text.find('=', nl) != std::string::npos) {
    try {
      worlds::ParseScenario(text.substr(0, nl), "fuzz.yaml", {text.substr(nl + 1)});
    } catch (const worlds::ScenarioError& e) {
      if (std::string bad = CheckMessage(e.what()); !bad.empty()) return bad;
    }
  }
  return "";
}

}  // namespace raven::fuzz
