// ParseScenario: text -> YAML tree -> --set overrides -> the sections, in
// order (the order in which errors are found) -> WorldSpec.
#include <algorithm>
#include <cstdio>

#include <yaml-cpp/depthguard.h>

#include "worlds/scenario/internal/sections.h"

namespace raven::worlds {
namespace {

using scenario_internal::Field;
using scenario_internal::Source;

// "source:line:col" of a 0-based place.
std::string At(const std::string& source, int line, int col) {
  return source + ":" + std::to_string(line + 1) + ":" + std::to_string(col + 1);
}

// YAML is text: a control character other than tab, newline or carriage
// return (a NUL, say) means a binary file, not a typo.
void RefuseBinary(const std::string& text, const std::string& source) {
  int line = 0, col = 0;
  for (unsigned char c : text) {
    if (c < 0x20 && c != '\t' && c != '\n' && c != '\r') {
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02x", c);
      throw ScenarioError(At(source, line, col) + ": error: binary data (byte " + hex + "), not a YAML scenario");
    }
    if (c == '\n') {
      ++line;
      col = 0;
    } else {
      ++col;
    }
  }
}

// The offset of the first byte of `s` that is not part of well-formed
// UTF-8 (no overlong forms, no surrogates, nothing past U+10FFFF), or npos.
size_t FirstNonUtf8(const std::string& s) {
  const auto* b = reinterpret_cast<const unsigned char*>(s.data());
  const size_t n = s.size();
  for (size_t i = 0; i < n;) {
    const unsigned char c = b[i];
    if (c < 0x80) {
      ++i;
      continue;
    }
    size_t len = 0;
    unsigned lo = 0x80, hi = 0xbf;  // the allowed range of the second byte
    if (c >= 0xc2 && c <= 0xdf)
      len = 2;
    else if (c == 0xe0)
      len = 3, lo = 0xa0;
    else if (c == 0xed)
      len = 3, hi = 0x9f;
    else if (c >= 0xe1 && c <= 0xef)
      len = 3;
    else if (c == 0xf0)
      len = 4, lo = 0x90;
    else if (c == 0xf4)
      len = 4, hi = 0x8f;
    else if (c >= 0xf1 && c <= 0xf3)
      len = 4;
    else
      return i;
    if (i + len > n || b[i + 1] < lo || b[i + 1] > hi) return i;
    for (size_t k = 2; k < len; ++k)
      if (b[i + k] < 0x80 || b[i + k] > 0xbf) return i;
    i += len;
  }
  return std::string::npos;
}

// A scenario's text goes into every summary.json (JSON is UTF-8): a byte
// that is not UTF-8, in a comment as in a name, is refused here, where it
// is, rather than after the flight when the summary cannot be written.
void RefuseNonUtf8(const std::string& text, const std::string& source, const std::vector<std::string>& overrides) {
  const size_t at = FirstNonUtf8(text);
  if (at != std::string::npos) {
    int line = 0, col = 0;
    for (size_t i = 0; i < at; ++i) {
      if (text[i] == '\n') {
        ++line;
        col = 0;
      } else {
        ++col;
      }
    }
    char hex[8];
    std::snprintf(hex, sizeof hex, "0x%02x", static_cast<unsigned char>(text[at]));
    throw ScenarioError(At(source, line, col) + ": error: byte " + hex +
                        " is not UTF-8 (a scenario is UTF-8 text; save the file as UTF-8)");
  }
  for (const std::string& kv : overrides) {
    const size_t k = FirstNonUtf8(kv);
    if (k == std::string::npos) continue;
    std::string shown = kv.substr(0, std::min<size_t>(k, 80));
    throw ScenarioError("--set " + shown + "...: error: byte " + [&] {
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02x", static_cast<unsigned char>(kv[k]));
      return std::string(hex);
    }() + " of the override is not UTF-8");
  }
}

// The YAML tree, a mapping at the top (an empty text is an empty mapping).
YAML::Node LoadYaml(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    // Every document: one after a '---' or '...' would otherwise be ignored
    // without a word; a scenario file is one document.
    const std::vector<YAML::Node> docs = YAML::LoadAll(text);
    if (!docs.empty()) root = docs.front();
    for (size_t k = 1; k < docs.size(); ++k)
      if (docs[k].IsDefined() && !docs[k].IsNull()) {
        const YAML::Mark m = docs[k].Mark();
        throw ScenarioError(At(source, std::max(0, m.line), std::max(0, m.column)) +
                            ": error: a second YAML document (after '---' or '...'): a scenario file is one "
                            "document, and the rest would be ignored");
      }
  } catch (const YAML::DeepRecursion& e) {
    throw ScenarioError(At(source, std::max(0, e.mark.line), std::max(0, e.mark.column)) +
                        ": error: invalid YAML: nested too deeply (" + std::to_string(e.depth()) + " levels)");
  } catch (const YAML::Exception& e) {
    throw ScenarioError(At(source, std::max(0, e.mark.line), std::max(0, e.mark.column)) +
                        ": error: invalid YAML: " + e.msg);
  }
  if (root.IsNull() || !root.IsDefined()) root = YAML::Node(YAML::NodeType::Map);
  if (!root.IsMap()) {
    const YAML::Mark m = root.Mark();
    throw ScenarioError(At(source, std::max(0, m.line), std::max(0, m.column)) +
                        ": error: expected a mapping of scenario keys at the top level");
  }
  return root;
}

// The sections in the order they are read; a later one may check against an earlier.
WorldSpec Parse(const Field& root) {
  using namespace scenario_internal;
  WorldSpec w;
  if (!root.present()) root.fail("the scenario is empty");
  root.only_keys({"name",      "duration",  "dt",         "seed",    "gravity", "delay",    "design_delay",
                  "room",      "obstacles", "rates",      "noise",   "crash",   "vehicles", "failures",
                  "formation", "propwash",  "collisions", "outputs", "camera",  "inject",   "dynamics",
                  "actuators", "health",    "mission",    "aero",    "wind",    "linear"});
  ParseTopLevel(root, w);
  ParseDynamics(root, w);
  ParseRoom(root["room"], w.room);
  ParseRates(root["rates"], w.dt_s, w.rates);
  ParseNoise(root["noise"], w.noise);
  ParseCrash(root["crash"], w.crash);
  ParseObstacles(root["obstacles"], w.obstacles);
  CheckObstaclesFitRoom(root["obstacles"], w);
  ParseFormation(root["formation"], w);
  ParseVehicles(root, w);
  PlaceOnFormationSlots(root, w);
  CheckFormationSlotsApart(root["formation"], w);
  CheckListedVehiclesApart(root["vehicles"], w);
  CheckVehiclesStartInRoom(root, w);
  CheckCameraTarget(root["camera"], w);
  ParseFailures(root["failures"], w);
  CheckFailuresWithinRun(root, w);
  ParseInject(root["inject"], w);
  ParsePropwash(root["propwash"], w.formation.enabled, w.propwash);
  ParseCollisions(root["collisions"], w.physics.collisions);
  ParseOutputs(root["outputs"], w.outputs);
  ParseHealth(root["health"], w.health);
  ParseMission(root["mission"], w);
  ParseAero(root["aero"], w.air.aero);
  ParseWind(root["wind"], w);
  return w;
}

// "dir/name.yaml" -> "name": a scenario's default name.
std::string Stem(const std::string& path) {
  std::string s = path.substr(path.find_last_of('/') + 1);
  const size_t dot = s.rfind('.');
  return dot == std::string::npos ? s : s.substr(0, dot);
}

WorldSpec ParseScenarioText(const std::string& text, const std::string& source,
                            const std::vector<std::string>& overrides) {
  Source src{source, {}, {}};
  scenario_internal::RefuseControlCharacters(overrides);
  RefuseBinary(text, source);
  RefuseNonUtf8(text, source, overrides);
  YAML::Node root = LoadYaml(text, source);
  WorldSpec w;
  // Any yaml-cpp exception a check did not foresee still names a place.
  try {
    for (const auto& kv : overrides) scenario_internal::ApplyOverride(root, kv, src);
    w = Parse(Field(root, "", &src, root.Mark()));
  } catch (const YAML::Exception& e) {
    throw ScenarioError(At(source, std::max(0, e.mark.line), std::max(0, e.mark.column)) + ": error: " + e.msg);
  }
  w.origin.source = source;
  w.origin.text = text;
  w.origin.content_hash = ContentHash(text);
  w.origin.overrides = overrides;
  if (w.name.empty()) w.name = Stem(source);
  return w;
}

}  // namespace

WorldSpec ParseScenario(const std::string& text, const std::string& source, const std::vector<std::string>& overrides) {
  try {
    return ParseScenarioText(text, source, overrides);
  } catch (const ScenarioError& e) {
    throw ScenarioError(scenario_internal::OneLine(e.what()));
  }
}

}  // namespace raven::worlds
