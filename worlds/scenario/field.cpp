#include "worlds/scenario/internal/field.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "engine/format.h"
#include "worlds/scenario/scenario.h"

namespace raven::worlds::scenario_internal {

std::string Clip(const std::string& s, size_t n) { return s.size() > n ? s.substr(0, n) + "..." : s; }

std::string Num(double v) { return engine::Significant(v, 6); }

std::string Join(const std::vector<std::string>& v) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + v[i];
  return s;
}

std::string OneLine(const std::string& msg) {
  std::string out;
  for (unsigned char c : msg) {
    if (c == '\n')
      out += "\\n";
    else if (c == '\r')
      out += "\\r";
    else if (c < 0x20 || c == 0x7f) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02x", c);
      out += hex;
    } else {
      out += static_cast<char>(c);
    }
  }
  constexpr size_t kMax = 400;
  if (out.size() > kMax) out = out.substr(0, kMax) + "...";
  return out;
}

std::string Field::where() const {
  for (std::string p = path_;; p = p.substr(0, p.rfind('.'))) {
    if (src_->overridden.count(p)) return "--set " + Clip(p);
    if (const auto made = src_->made.find(p); made != src_->made.end()) return "--set " + Clip(made->second);
    if (p.find('.') == std::string::npos) break;
  }
  const YAML::Mark m = present() ? node_.Mark() : parent_mark_;
  // A node without a place (an empty file's root) is at the file's start.
  if (m.line < 0) return src_->file + ":1:1";
  return src_->file + ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1);
}

void Field::fail(const std::string& msg) const {
  throw ScenarioError(where() + ": error: " + (path_.empty() ? "" : path_ + ": ") + msg);
}

std::string Field::warning(const std::string& msg) const {
  return OneLine(where() + ": warning: " + (path_.empty() ? "" : path_ + ": ") + msg);
}

bool Field::overridden() const { return src_->overridden.count(path_) > 0; }

Field Field::operator[](const std::string& key) const {
  const YAML::Node child = (present() && node_.IsMap()) ? node_[key] : YAML::Node(YAML::NodeType::Undefined);
  return Field(child, path_.empty() ? key : path_ + "." + key, src_, Mark());
}

Field Field::at(size_t i) const {
  const YAML::Node child = (present() && node_.IsSequence()) ? node_[i] : YAML::Node(YAML::NodeType::Undefined);
  return Field(child, path_ + "." + std::to_string(i), src_, Mark());
}

void Field::expect_map() const {
  if (present() && !node_.IsMap()) fail("expected a mapping of keys, got " + Describe());
}

void Field::expect_sequence() const {
  if (present() && !node_.IsSequence()) fail("expected a list, got " + Describe());
}

void Field::only_keys(const std::vector<std::string>& known) const {
  expect_map();
  if (!present()) return;
  std::set<std::string> seen;
  for (const auto& kv : node_) {
    if (!kv.first.IsScalar()) {
      Field f(kv.first, path_, src_, Mark());
      f.fail("a key must be a plain name, not a list or a mapping");
    }
    const std::string key = kv.first.Scalar();
    if (!seen.insert(key).second) {
      Field f(kv.first, path_.empty() ? key : path_ + "." + key, src_, Mark());
      f.fail("duplicate key '" + key + "' (each key may appear once)");
    }
    bool ok = false;
    for (const auto& k : known) ok = ok || k == key;
    if (!ok) {
      Field f(kv.first, path_.empty() ? key : path_ + "." + key, src_, Mark());
      f.fail("unknown key '" + key + "' (known: " + Join(known) + ")");
    }
  }
}

double Field::number(double def) const {
  if (!present()) return def;
  if (!node_.IsScalar()) fail("expected a number, got " + Describe());
  double v;
  try {
    v = node_.as<double>();
  } catch (const YAML::Exception&) {
    fail("expected a number, got '" + node_.Scalar() + "'");
  }
  if (!std::isfinite(v)) fail("expected a finite number, got '" + node_.Scalar() + "'");
  return v;
}

double Field::number(double def, double lo, double hi, const char* unit) const {
  const double v = number(def);
  if (v < lo || v > hi) fail("value " + Num(v) + " out of range [" + Num(lo) + ", " + Num(hi) + "] " + unit);
  return v;
}

double Field::positive(double def, const char* unit) const {
  const double v = number(def);
  if (!(v > 0)) fail("must be > 0 " + std::string(unit) + ", got " + Num(v));
  return v;
}

long long Field::integer(long long def, long long lo, long long hi) const {
  if (!present()) return def;
  long long v;
  try {
    v = node_.as<long long>();
  } catch (const YAML::Exception&) {
    fail("expected an integer, got " + Describe());
  }
  if (v < lo || v > hi)
    fail("value " + std::to_string(v) + " out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return v;
}

bool Field::boolean(bool def) const {
  if (!present()) return def;
  try {
    return node_.as<bool>();
  } catch (const YAML::Exception&) {
    fail("expected true or false, got " + Describe());
  }
}

std::string Field::string(const std::string& def) const {
  if (!present()) return def;
  if (!node_.IsScalar()) fail("expected a string, got " + Describe());
  return node_.Scalar();
}

Eigen::VectorXd Field::vector(const Eigen::VectorXd& def, int n) const {
  if (!present()) return def;
  if (!node_.IsSequence() || static_cast<int>(node_.size()) != n)
    fail("expected a list of " + std::to_string(n) + " numbers, got " + Describe());
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = at(i).number(0.0);
  return v;
}

std::string Field::Describe() const {
  if (!present()) return "nothing";
  if (node_.IsSequence()) return "a list";
  if (node_.IsMap()) return "a mapping";
  return "'" + node_.Scalar() + "'";
}

}  // namespace raven::worlds::scenario_internal
