// The YAML field wrapper of the scenario parser: a node with its dotted
// path, so every error names the field and its file:line:col (or the --set
// that gave it). Internal: included by worlds/scenario/*.cpp and tests only.
#pragma once

#include <map>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <yaml-cpp/yaml.h>

namespace raven::worlds::scenario_internal {

// Where the fields came from: the file, plus the paths that --set replaced,
// and the mappings a --set made on its way to its key (a.b=1 without an `a`
// in the file makes `a`), by path, with the --set key that made them.
struct Source {
  std::string file;
  std::set<std::string> overridden;
  std::map<std::string, std::string> made;
};

// A --set key as it appears in messages: cut short when very long, so the
// message keeps its ": error: " (found by the fuzzer).
std::string Clip(const std::string& s, size_t n = 80);
// A number as a message shows it (ostream default format).
std::string Num(double v);
// "a, b, c".
std::string Join(const std::vector<std::string>& v);
// Error messages are one line of reasonable length whatever the input:
// control characters quoted, a long scalar cut short.
std::string OneLine(const std::string& msg);

// A YAML node with its dotted path; the readers return a default when the
// field is absent and fail with a located ScenarioError when it is wrong.
class Field {
 public:
  Field(YAML::Node node, std::string path, const Source* src, YAML::Mark parent_mark)
      : node_(std::move(node)), path_(std::move(path)), src_(src), parent_mark_(parent_mark) {}

  // The dotted path ("" at the root).
  const std::string& path() const { return path_; }
  // Given and not null.
  bool present() const { return node_.IsDefined() && !node_.IsNull(); }
  // The YAML node itself.
  const YAML::Node& node() const { return node_; }

  // "file:line:col" of the field (its parent's when absent), or "--set KEY".
  std::string where() const;
  // Throws ScenarioError "where: error: path: msg".
  [[noreturn]] void fail(const std::string& msg) const;
  // "where: warning: path: msg", one line: for WorldSpec::warnings.
  std::string warning(const std::string& msg) const;
  // Replaced by a --set of this very path (not of a section above it).
  bool overridden() const;

  // A key of a mapping (absent when this is not a mapping).
  Field operator[](const std::string& key) const;
  // An entry of a list (absent when this is not a list).
  Field at(size_t i) const;
  // Entries of a list or keys of a mapping; 0 when absent.
  size_t size() const { return present() ? node_.size() : 0; }

  // Fails unless absent or a mapping.
  void expect_map() const;
  // Fails unless absent or a list.
  void expect_sequence() const;
  // Fails on any key not in `known`, on a key given twice, and on a key
  // that is not a plain name (a list or a mapping used as a key).
  void only_keys(const std::vector<std::string>& known) const;

  // A finite number, or `def` when absent.
  double number(double def) const;
  // A number in [lo, hi] `unit`.
  double number(double def, double lo, double hi, const char* unit) const;
  // A number > 0 `unit`.
  double positive(double def, const char* unit) const;
  // An integer in [lo, hi].
  long long integer(long long def, long long lo, long long hi) const;
  // true or false.
  bool boolean(bool def) const;
  // A scalar as text.
  std::string string(const std::string& def) const;
  // A list of exactly n numbers.
  Eigen::VectorXd vector(const Eigen::VectorXd& def, int n) const;

 private:
  YAML::Mark Mark() const { return present() ? node_.Mark() : parent_mark_; }
  std::string Describe() const;

  YAML::Node node_;
  std::string path_;
  const Source* src_;
  YAML::Mark parent_mark_;
};

}  // namespace raven::worlds::scenario_internal
