// --set key=value: overrides applied to the YAML tree before it is parsed,
// so an overridden field is checked as if the file had said it.
#include <cstdlib>
#include <sstream>

#include "worlds/scenario/internal/sections.h"

namespace raven::worlds::scenario_internal {
namespace {

// "a.b.0.c" -> {"a", "b", "0", "c"}; an empty part is an error.
std::vector<std::string> SplitPath(const std::string& path) {
  std::vector<std::string> parts;
  std::stringstream ss(path);
  for (std::string p; std::getline(ss, p, '.');) parts.push_back(p);
  for (const std::string& p : parts)
    if (p.empty()) throw ScenarioError("--set " + Clip(path) + ": error: empty key in the dotted path");
  if (parts.empty()) throw ScenarioError("--set " + Clip(path) + ": error: expected key=value");
  return parts;
}

// The node that holds the path's last part, made (as mappings) where
// missing; what it made is recorded in src.made, so that an error found in
// it names this --set, not the file.
YAML::Node WalkToParent(YAML::Node& root, const std::string& path, const std::vector<std::string>& parts, Source& src) {
  // yaml-cpp nodes are handles: walking with operator[] on copies edits root.
  std::vector<YAML::Node> chain{root};
  std::string walked;  // the dotted path of parts[0..i]
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    YAML::Node cur = chain.back();
    const std::string& p = parts[i];
    walked += (i == 0 ? "" : ".") + p;
    if (cur.IsSequence()) {
      char* end = nullptr;
      const long idx = std::strtol(p.c_str(), &end, 10);
      if (*end || idx < 0 || idx >= static_cast<long>(cur.size()))
        throw ScenarioError("--set " + Clip(path) + ": error: '" + p + "' is not an index of the list (0.." +
                            std::to_string(static_cast<long>(cur.size()) - 1) + ")");
      chain.push_back(cur[idx]);
    } else if (cur.IsMap() || cur.IsNull() || !cur.IsDefined()) {
      if (!cur[p]) {
        cur[p] = YAML::Node(YAML::NodeType::Map);
        src.made.emplace(walked, path);
      }
      chain.push_back(cur[p]);
    } else {
      throw ScenarioError("--set " + Clip(path) + ": error: '" + (i > 0 ? parts[i - 1] : std::string()) +
                          "' is a single value, it has no key '" + p + "'");
    }
  }
  return chain.back();
}

}  // namespace

void RefuseControlCharacters(const std::vector<std::string>& overrides) {
  // A control character (a NUL cuts a message short) is refused before the
  // override is read (found by the fuzzer).
  for (const std::string& kv : overrides)
    for (unsigned char c : kv)
      if (c < 0x20 || c == 0x7f)
        throw ScenarioError("--set " + Clip(OneLine(kv)) + ": error: control character in the override");
}

void ApplyOverride(YAML::Node& root, const std::string& kv, Source& src) {
  const size_t eq = kv.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ScenarioError("--set " + Clip(kv) + ": error: expected key=value (for example --set duration=2)");
  const std::string path = kv.substr(0, eq);
  YAML::Node value;
  try {
    value = YAML::Load(kv.substr(eq + 1));
  } catch (const YAML::Exception& e) {
    throw ScenarioError("--set " + Clip(path) + ": error: cannot parse value: " + e.msg);
  }
  const std::vector<std::string> parts = SplitPath(path);
  // No value (--set duration=, or null) would drop the file's value for the
  // default without a word: the override must give one.
  if (value.IsNull()) {
    const bool empty = kv.find_first_not_of(" \t", eq + 1) == std::string::npos;
    throw ScenarioError(
        "--set " + Clip(path) + ": error: " +
        (empty ? std::string("no value after '='") : "'" + Clip(kv.substr(eq + 1)) + "' is YAML's null, not a value") +
        ": give the key a value; a null one would drop the file's for the default without a word");
  }
  YAML::Node parent = WalkToParent(root, path, parts, src);
  const std::string& last = parts.back();
  if (parent.IsSequence()) {
    char* end = nullptr;
    const long idx = std::strtol(last.c_str(), &end, 10);
    if (*end || idx < 0 || idx >= static_cast<long>(parent.size()))
      throw ScenarioError("--set " + Clip(path) + ": error: '" + last + "' is not an index of the list");
    parent[idx] = value;
  } else if (parent.IsMap() || parent.IsNull() || !parent.IsDefined()) {
    parent[last] = value;
  } else {
    throw ScenarioError("--set " + Clip(path) + ": error: the parent of '" + last +
                        "' is a single value, not a mapping");
  }
  src.overridden.insert(path);
}

}  // namespace raven::worlds::scenario_internal
