// Run outputs: a CSV time series and a JSON summary, each written to a
// temporary name and renamed when complete, so a file that exists under its
// final name is never a partial one.
#pragma once

#include <cstdint>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace raven::engine {

// A file that could not be written (a full disk, a refused rename): a
// failure while running, exit 1, unlike a bad --out found before (exit 2).
class WriteError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One output file written the safe way: to `path`.partial, created afresh
// (an entry already at that name, a symbolic link included, is removed first
// and never followed: O_CREAT|O_EXCL|O_NOFOLLOW), every write checked, then
// renamed over `path` by commit(), which replaces whatever entry is there
// without writing through it. A file is never under its final name unless
// every byte of it was written and closed without error. Not committed, the
// .partial stays (what was written, never a complete result).
class AtomicFile {
 public:
  // Throws WriteError naming the file if the temporary cannot be created.
  explicit AtomicFile(const std::string& path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  // Throws WriteError "cannot write PATH: <why>" on a failed or short write.
  void write(const char* data, size_t n);
  void write(const std::string& s) { write(s.data(), s.size()); }
  // Closes (checked) and renames into place; throws naming the file.
  void commit();
  const std::string& path() const { return path_; }

 private:
  std::string path_, tmp_;
  int fd_ = -1;
};

// Writes all of `n` bytes to `fd`, retrying short writes and EINTR; throws
// WriteError "cannot write NAME: <strerror>" when the system refuses
// (ENOSPC on a full disk). AtomicFile's writes go through it.
void WriteAll(int fd, const char* data, size_t n, const std::string& name);

// One writer per output folder: takes an exclusive lock (flock, LOCK_NB) on
// DIR/.raven.lock, held until the process ends, and records this process's
// pid in it. Empty on success (also when this process holds it already),
// else one line "DIR is being written by another raven (pid N)".
std::string LockOutputDir(const std::string& dir);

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
  void spill();  // buf_ to the file
  std::string path_;
  AtomicFile file_;
  std::string buf_;  // rows not yet written
  size_t ncols_ = 0;
  size_t rows_ = 0;
  bool closed_ = false;
};

// Writes `text` to `path` atomically through AtomicFile.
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
