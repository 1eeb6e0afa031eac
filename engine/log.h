// Run outputs: a CSV time series and a JSON summary, each written to a
// temporary name and renamed when complete, so a file that exists under its
// final name is never a partial one.
#pragma once

#include <cstdint>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <optional>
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
  // Closes (checked) without renaming, for a Publication; returns the
  // temporary's name.
  std::string close();
  const std::string& path() const { return path_; }

 private:
  std::string path_, tmp_;
  int fd_ = -1;
};

// Writes all of `n` bytes to `fd`, retrying short writes and EINTR; throws
// WriteError "cannot write NAME: <strerror>" when the system refuses
// (ENOSPC on a full disk). AtomicFile's writes go through it.
void WriteAll(int fd, const char* data, size_t n, const std::string& name);

// One writer per result. A result folder's lock is an exclusive flock on
// DIR/.raven.lock (its content the holder's pid, for the refusal's message),
// taken on a descriptor of the writer's own: flock conflicts between open
// file descriptions, so two threads of one process, each with its lock,
// refuse each other as two processes do.
//
// A folder also records what kind of result it holds in DIR/.raven-kind
// ("run", "compare", "compare-run": one run of the compare in the folder
// above, "sweep"); a writer of another kind is refused. A folder written
// before the record existed is known by its files (sweep.json: a sweep,
// compare.csv: a compare, summary.json: a run, or a compare's run when the
// folder above holds compare.csv).
class OutputLock {
 public:
  OutputLock() = default;
  OutputLock(OutputLock&& o) noexcept;
  OutputLock& operator=(OutputLock&& o) noexcept;
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;
  ~OutputLock();  // releases (and removes a file lock's lock file)
  void release();

 private:
  friend std::string TakeOutputLock(const std::string&, const std::string&, OutputLock*);
  friend std::string TakeFileLock(const std::string&, OutputLock*);
  int fd_ = -1;
  std::string remove_;  // a file lock's lock file, removed while still held
};

// Raven writes no result through a symbolic link at an output folder's
// own name (a run's folder, RUN/plots, DIR/view and its data/, a compare's
// runs, a sweep's points): "" if DIR is not one, else one line saying so
// and where it points. A link further up the path is the user's layout and
// is followed.
std::string RefuseLinkedFolder(const std::string& dir);

// RefuseLinkedFolder, then DIR created with its parents: "" on success,
// else one line (the link, or why it cannot be created).
std::string MakeOutputFolder(const std::string& dir);

// Takes DIR's lock for a writer of `kind` ("" checks no kind) into *lock,
// refusing a DIR that is a symbolic link (RefuseLinkedFolder),
// held until *lock is released or destroyed. Empty on success, else one
// line: "DIR is being written by another raven (pid N)", or "DIR holds a
// KIND's results; a KIND2 does not write into it". When this process holds
// the folder through LockOutputDir (a command's own lock) the lock is that
// one and *lock stays empty.
std::string TakeOutputLock(const std::string& dir, const std::string& kind, OutputLock* lock);

// One writer per file not in a result folder of its own (a video): an
// exclusive flock on PATH.lock, removed when released. Empty on success,
// else "PATH is being written by another raven (pid N)".
std::string TakeFileLock(const std::string& path, OutputLock* lock);
// TakeFileLock held until the process ends (a command's video, taken before
// any work); TakeFileLock in this process then leaves its lock empty.
std::string LockOutputFile(const std::string& path);

// TakeOutputLock held until the process ends: a command's lock on its
// output folder, taken before any work. Empty on success (also when this
// process holds it so already), else why not.
std::string LockOutputDir(const std::string& dir, const std::string& kind = "");

// The kind of result DIR holds (see OutputLock), "" if none.
std::string OutputKind(const std::string& dir);

// Files published together: each written complete to its temporary
// (AtomicFile::close, CsvLog::finish), then publish() renames them all
// over their final names, in the order staged, and removes the retired
// names (an earlier result's file this one does not replace), with SIGINT,
// SIGTERM, SIGHUP and SIGQUIT held off until it is done. An interrupt
// therefore leaves the previous complete result or the new one, never a
// mix; before publish(), nothing under a final name has changed.
class Publication {
 public:
  void stage(const std::string& temporary, const std::string& final_name);
  void retire(const std::string& final_name);
  void append(Publication&& other);
  // Throws WriteError naming the file on a refused rename.
  void publish();
  bool empty() const { return staged_.empty() && retired_.empty(); }

 private:
  std::vector<std::pair<std::string, std::string>> staged_;
  std::vector<std::string> retired_;
};

class CsvLog {
 public:
  // Opens `path`.partial for writing; throws std::runtime_error on failure.
  CsvLog(const std::string& path, const std::vector<std::string>& columns);
  ~CsvLog();
  void row(const std::vector<double>& values);
  // Flushes and renames to the final path.
  void close();
  // Flushes and closes without renaming; returns the temporary's name (for
  // a Publication).
  std::string finish();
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

// The largest JSON file Raven reads back (a run's or a sweep's
// summary.json): its two copies of a scenario are at most 1 MiB each, and
// what is left is the run's events; 64 MiB bounds the memory a damaged or
// hostile file can take.
constexpr size_t kMaxJsonFileBytes = size_t{64} << 20;
// A JSON object read from a regular file of at most kMaxJsonFileBytes;
// nullopt with `why` (one phrase naming the file: missing, not a regular
// file, too large, does not parse, not an object) otherwise.
std::optional<nlohmann::json> ReadJsonObject(const std::string& path, std::string* why);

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
