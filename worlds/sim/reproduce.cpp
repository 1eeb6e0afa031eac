#include "worlds/sim/reproduce.h"

#include <algorithm>
#include <fstream>
#include <iterator>
#include <vector>
#include <sstream>

#include <nlohmann/json.hpp>

namespace raven::worlds {

bool IsRunSummary(const std::string& path) {
  return path.size() >= 5 && path.compare(path.size() - 5, 5, ".json") == 0;
}

namespace {

// "path:line:col" of the byte at offset `at` of `text`.
std::string Place(const std::string& path, const std::string& text, size_t at) {
  int line = 1, col = 1;
  for (size_t i = 0; i < at && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return path + ":" + std::to_string(line) + ":" + std::to_string(col);
}

// Where the key `key` of the summary's top-level object is written (its
// opening quote), or the file's start if it cannot be found.
std::string KeyPlace(const std::string& path, const std::string& text, const std::string& key) {
  const size_t at = text.find("\"" + key + "\"");  // inside a string a quote is escaped: \"key\" does not match
  return at == std::string::npos ? path + ":1:1" : Place(path, text, at);
}

// A recorded string as a message shows it: printable, one line, short.
std::string OneLineHash(const std::string& s) {
  std::string out;
  for (unsigned char c : s.substr(0, 40)) out += c < 0x20 || c >= 0x7f ? '?' : static_cast<char>(c);
  return "'" + out + (s.size() > 40 ? "...'" : "'");
}

}  // namespace

RecordedRun LoadRunSummary(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioError(path + ":1:1: error: cannot open the run summary");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // Line and column of the byte where parsing stopped.
    throw ScenarioError(Place(path, text, e.byte > 0 ? e.byte - 1 : 0) + ": error: invalid JSON");
  }
  auto need = [&](const char* key, bool ok) {
    if (!j.is_object() || !j.contains(key) || !ok)
      throw ScenarioError(path + ":1:1: error: " + key +
                          ": missing or of the wrong type (is this a summary.json written by raven run?)");
  };
  need("scenario_text", j.is_object() && j.contains("scenario_text") && j["scenario_text"].is_string());
  need("seed", j.contains("seed") && j["seed"].is_number_unsigned());
  need("source", j.contains("source") && j["source"].is_string());
  need("scenario_hash", j.contains("scenario_hash") && j["scenario_hash"].is_string());
  const bool has_overrides = j.contains("overrides") && j["overrides"].is_array();
  need("overrides", has_overrides);
  std::vector<std::string> overrides;
  for (const auto& o : j["overrides"]) {
    if (!o.is_string()) need("overrides", false);
    overrides.push_back(o.get<std::string>());
  }
  // The text is the run's only if it still has the content hash the run
  // recorded: an edit (even a comment) makes it another scenario.
  const std::string recorded_hash = j["scenario_hash"].get<std::string>();
  const std::string hash = ContentHash(j["scenario_text"].get<std::string>());
  if (hash != recorded_hash)
    throw ScenarioError(KeyPlace(path, text, "scenario_text") + ": error: scenario_text: its content hash is " + hash +
                        ", the summary records scenario_hash " + OneLineHash(recorded_hash) +
                        ": the recorded scenario was edited, so it is not the run this summary reports");
  RecordedRun r;
  // Errors in the recorded scenario name the summary and the scenario's own lines.
  r.spec = ParseScenario(j["scenario_text"].get<std::string>(), path + " (scenario_text)", overrides);
  r.spec.origin.source = j["source"].get<std::string>();
  r.spec.seed = j["seed"].get<uint64_t>();
  if (j.contains("scenario") && j["scenario"].is_string()) r.spec.name = j["scenario"].get<std::string>();
  if (j.contains("state_hash") && j["state_hash"].is_string()) r.state_hash = j["state_hash"].get<std::string>();
  if (j.contains("build") && j["build"].is_string()) r.build = j["build"].get<std::string>();
  if (j.contains("steps") && j["steps"].is_number_integer()) r.steps = j["steps"].get<long long>();
  r.summary = std::move(j);
  return r;
}

namespace {

std::string Shown(const nlohmann::json& v) {
  if (v.is_null()) return "absent";
  std::string s = v.dump();
  return s.size() > 60 ? s.substr(0, 57) + "..." : s;
}

std::string Difference(const nlohmann::json& a, const nlohmann::json& b, const std::string& path, bool top) {
  static const char* kNotTheRun[] = {"wall_s", "realtime_factor", "command", "build"};
  if (a.is_object() && b.is_object()) {
    std::vector<std::string> keys;
    for (auto it = a.begin(); it != a.end(); ++it) keys.push_back(it.key());
    for (auto it = b.begin(); it != b.end(); ++it)
      if (!a.contains(it.key())) keys.push_back(it.key());
    for (const std::string& k : keys) {
      if (top && std::find(std::begin(kNotTheRun), std::end(kNotTheRun), k) != std::end(kNotTheRun)) continue;
      const std::string p = path.empty() ? k : path + "." + k;
      const nlohmann::json none;
      const std::string d = Difference(a.contains(k) ? a[k] : none, b.contains(k) ? b[k] : none, p, false);
      if (!d.empty()) return d;
    }
    return "";
  }
  if (a.is_array() && b.is_array() && a.size() == b.size()) {
    for (size_t i = 0; i < a.size(); ++i) {
      const std::string d = Difference(a[i], b[i], path + "." + std::to_string(i), false);
      if (!d.empty()) return d;
    }
    return "";
  }
  if (a == b) return "";
  return path + " recorded " + Shown(a) + ", now " + Shown(b);
}

}  // namespace

std::string SummaryDifference(const nlohmann::json& recorded, const nlohmann::json& now) {
  return Difference(recorded, now, "", true);
}

}  // namespace raven::worlds
