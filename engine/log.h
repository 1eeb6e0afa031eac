// Run outputs: a CSV time series and a JSON summary, each written to a
// temporary name and renamed when complete, so a file that exists under its
// final name is never a partial one.
#pragma once

#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace raven::engine {

class CsvLog {
 public:
  // Opens `path`.partial for writing; throws std::runtime_error on failure.
  CsvLog(const std::string& path, const std::vector<std::string>& columns);
  ~CsvLog();
  void row(const std::vector<double>& values);
  // Flushes and renames to the final path.
  void close();
  size_t columns() const { return ncols_; }
  size_t rows() const { return rows_; }

 private:
  std::string path_;
  std::ofstream out_;
  size_t ncols_ = 0;
  size_t rows_ = 0;
  bool closed_ = false;
};

// Writes `text` to `path` atomically: to `path`.partial, then renamed.
// Throws std::runtime_error naming the file on failure.
void WriteTextAtomic(const std::string& path, const std::string& text);
// Writes `j` (pretty-printed) to `path` atomically.
void WriteJsonAtomic(const std::string& path, const nlohmann::json& j);

// Empty if a file can be created at `path` (its folder is created if need
// be), else one line "WHAT: ..." saying why not. For checking output
// paths before any simulation time is spent.
std::string CheckWritableFile(const std::string& path, const std::string& what);
// The same for a folder to write files in (created if need be).
std::string CheckWritableDir(const std::string& dir, const std::string& what);

// FNV-1a hash over raw bytes of doubles: the state hash of determinism tests.
class StateHasher {
 public:
  void add(double v);
  template <typename Vec>
  void add_all(const Vec& v) {
    for (int i = 0; i < v.size(); ++i) add(v[i]);
  }
  uint64_t value() const { return h_; }
  std::string hex() const;

 private:
  uint64_t h_ = 1469598103934665603ULL;
};

}  // namespace raven::engine
