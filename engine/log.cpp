#include "engine/log.h"
#include "engine/format.h"

#include <charconv>

#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <set>

#include <cstdio>
#include <cstring>
#include <iomanip>
#include <sstream>
#include <stdexcept>

namespace raven::engine {

namespace {

std::string Why(int err) { return std::strerror(err); }

}  // namespace

void WriteAll(int fd, const char* data, size_t n, const std::string& name) {
  while (n > 0) {
    const ssize_t w = ::write(fd, data, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      throw WriteError("cannot write " + name + ": " + Why(errno));
    }
    if (w == 0) throw WriteError("cannot write " + name + ": short write");
    data += w;
    n -= static_cast<size_t>(w);
  }
}

AtomicFile::AtomicFile(const std::string& path) : path_(path), tmp_(path + ".partial") {
  // A stale temporary (or a link planted there) goes; the new one is created,
  // never opened through whatever was at that name.
  if (::unlink(tmp_.c_str()) != 0 && errno != ENOENT && errno != EISDIR && errno != EPERM)
    throw WriteError("cannot write " + path_ + ": cannot remove " + tmp_ + ": " + Why(errno));
  fd_ = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd_ < 0) throw WriteError("cannot write " + path_ + ": cannot create " + tmp_ + ": " + Why(errno));
}

AtomicFile::~AtomicFile() {
  if (fd_ >= 0) ::close(fd_);  // not committed: stays as .partial
}

void AtomicFile::write(const char* data, size_t n) {
  if (fd_ < 0) throw std::logic_error("AtomicFile::write after commit: " + path_);
  WriteAll(fd_, data, n, path_);
}

std::string AtomicFile::close() {
  if (fd_ < 0) throw std::logic_error("AtomicFile::close twice: " + path_);
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) throw WriteError("cannot write " + path_ + ": " + Why(errno));
  return tmp_;
}

void AtomicFile::commit() {
  if (fd_ < 0) throw std::logic_error("AtomicFile::commit twice: " + path_);
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) throw WriteError("cannot write " + path_ + ": " + Why(errno));
  if (std::rename(tmp_.c_str(), path_.c_str()) != 0)
    throw WriteError("cannot write " + path_ + ": cannot rename " + tmp_ + ": " + Why(errno));
}

namespace {

namespace fs = std::filesystem;

// The folders this process holds through LockOutputDir, by canonical path,
// with the kind each was taken for; their descriptors stay open.
std::mutex& RegistryMutex() {
  static std::mutex mu;
  return mu;
}
std::map<std::string, std::string>& Claimed() {
  static std::map<std::string, std::string> held;
  return held;
}

// Their locks, released when the process exits normally (a video's lock
// file then goes); a process killed leaves a lock file no one holds, which
// the next writer takes.
std::vector<std::unique_ptr<OutputLock>>& Held() {
  static std::vector<std::unique_ptr<OutputLock>> held;
  return held;
}

std::string Canonical(const std::string& dir) {
  std::error_code ec;
  fs::path key = fs::weakly_canonical(fs::path(dir), ec);
  if (ec) key = fs::absolute(fs::path(dir), ec);
  return key.lexically_normal().string();
}

// A small regular file's text, read without following a link or blocking
// on a special file; "" if it is anything else.
std::string ReadSmallFile(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return "";
  struct stat st {};
  std::string text;
  if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size <= 4096) {
    text.resize(static_cast<size_t>(st.st_size));
    const ssize_t n = ::pread(fd, text.data(), text.size(), 0);
    text.resize(n > 0 ? static_cast<size_t>(n) : 0);
  }
  ::close(fd);
  return text;
}

bool Exists(const fs::path& p) {
  std::error_code ec;
  return fs::exists(fs::symlink_status(p, ec));
}

// "" when the lock is free to take, else the refusal (the holder's pid from the lock file).
std::string Busy(int fd, const std::string& what) {
  char b[32] = {};
  const ssize_t n = ::pread(fd, b, sizeof b - 1, 0);
  std::string pid;
  for (ssize_t i = 0; i < n && b[i] >= '0' && b[i] <= '9'; ++i) pid += b[i];
  return what + " is being written by another raven (pid " + (pid.empty() ? "unknown" : pid) + ")";
}

void RecordPid(int fd) {
  // The pid is for the refusal's message only: on a full disk the lock holds without it.
  const std::string me = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd, 0) == 0 && ::pwrite(fd, me.data(), me.size(), 0) != static_cast<ssize_t>(me.size()))
    (void)::ftruncate(fd, 0);
}

// "a run", "a compare", "a compare's run", "a sweep".
std::string KindName(const std::string& kind) {
  if (kind == "compare-run") return "one run of a compare";
  if (kind == "unknown") return "an unknown writer";
  return "a " + kind;
}

std::string KindRefusal(const std::string& dir, const std::string& have, const std::string& want) {
  return dir + " holds the results of " + KindName(have) + "; " + KindName(want) +
         " does not write into it (give another folder)";
}

// Checks (and, in a folder that holds nothing yet, records) that DIR is a
// folder of `kind`'s results. Called with DIR's lock held.
std::string CheckKind(const std::string& dir, const std::string& kind) {
  if (kind.empty()) return "";
  const std::string have = OutputKind(dir);
  if (have.empty()) {
    // Like the pid, the record is not the lock: on a full disk the folder is
    // still locked without it (and known by its files once written), and the
    // writes that fail are the results', reported as such.
    try {
      WriteTextAtomic((fs::path(dir) / ".raven-kind").string(), kind + "\n");
    } catch (const std::exception&) {
      std::error_code ec;
      fs::remove(fs::path(dir) / ".raven-kind.partial", ec);
    }
    return "";
  }
  if (have == kind) return "";
  return KindRefusal(dir, have, kind);
}

// Opens LOCK_PATH (created if absent, never through a link, never blocking
// on a special file), requires a regular file, and takes its exclusive flock
// without waiting. The descriptor (and its stat) on success, else why not,
// naming WHAT is being locked.
std::string OpenLocked(const std::string& lock_path, const std::string& what, int* fd_out, struct stat* st) {
  const int fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC, 0644);
  if (fd < 0) return "cannot lock " + what + ": " + lock_path + ": " + Why(errno);
  if (::fstat(fd, st) != 0 || !S_ISREG(st->st_mode)) {
    ::close(fd);
    return "cannot lock " + what + ": " + lock_path + " is not a regular file";
  }
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    const std::string msg =
        err == EWOULDBLOCK ? Busy(fd, what) : "cannot lock " + what + ": " + lock_path + ": " + Why(err);
    ::close(fd);
    return msg;
  }
  *fd_out = fd;
  return "";
}

}  // namespace

std::string OutputKind(const std::string& dir) {
  const fs::path d(dir);
  std::string k = ReadSmallFile((d / ".raven-kind").string());
  while (!k.empty() && (k.back() == '\n' || k.back() == '\r')) k.pop_back();
  if (k == "run" || k == "compare" || k == "compare-run" || k == "sweep") return k;
  if (!k.empty()) return "unknown";
  // Written before the record: known by its files.
  if (Exists(d / "sweep.json") || Exists(d / "runs.journal")) return "sweep";
  if (Exists(d / "compare.csv") || Exists(d / "compare.md")) return "compare";
  if (Exists(d / "summary.json") || Exists(d / "timeseries.csv")) {
    const fs::path up = fs::path(Canonical(dir)).parent_path();
    return Exists(up / "compare.csv") ? "compare-run" : "run";
  }
  return "";
}

OutputLock::OutputLock(OutputLock&& o) noexcept : fd_(o.fd_), remove_(std::move(o.remove_)) { o.fd_ = -1; }

OutputLock& OutputLock::operator=(OutputLock&& o) noexcept {
  if (this != &o) {
    release();
    fd_ = o.fd_;
    remove_ = std::move(o.remove_);
    o.fd_ = -1;
  }
  return *this;
}

OutputLock::~OutputLock() { release(); }

void OutputLock::release() {
  if (fd_ < 0) return;
  // Removed while held; a writer that opened it meanwhile finds, once it
  // has the lock, that the name no longer leads to its file, and tries anew.
  if (!remove_.empty()) ::unlink(remove_.c_str());
  ::close(fd_);
  fd_ = -1;
  remove_.clear();
}

namespace {

// Whether this process already holds `dir`'s lock (registered under
// `key`): true with `*refusal` empty when it holds it for `kind` (or no
// kind), and with the refusal when it holds it for another kind.
bool HeldHere(const std::string& key, const std::string& dir, const std::string& kind, std::string* refusal) {
  const std::lock_guard<std::mutex> g(RegistryMutex());
  const auto it = Claimed().find(key);
  if (it == Claimed().end()) return false;
  *refusal = kind.empty() || it->second.empty() || it->second == kind ? "" : KindRefusal(dir, it->second, kind);
  return true;
}

}  // namespace

std::string RefuseLinkedFolder(const std::string& dir) {
  std::string d = dir;
  while (d.size() > 1 && d.back() == '/') d.pop_back();  // "out/" names the link "out" too
  struct stat st {};
  if (d.empty() || ::lstat(d.c_str(), &st) != 0 || !S_ISLNK(st.st_mode)) return "";
  std::error_code ec;
  const fs::path to = fs::read_symlink(d, ec);
  return dir + " is a symbolic link" + (ec ? std::string() : " to " + to.string()) +
         ": raven writes no result through a link; give the folder itself";
}

std::string MakeOutputFolder(const std::string& dir) {
  if (std::string bad = RefuseLinkedFolder(dir); !bad.empty()) return bad;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir, ec)) return "cannot create folder " + dir + (ec ? ": " + ec.message() : "");
  return "";
}

std::string TakeOutputLock(const std::string& dir, const std::string& kind, OutputLock* lock) {
  lock->release();
  if (std::string bad = RefuseLinkedFolder(dir); !bad.empty()) return bad;
  const std::string key = Canonical(dir);
  if (std::string refusal; HeldHere(key, dir, kind, &refusal)) return refusal;
  const std::string path = (fs::path(dir) / ".raven.lock").string();
  int fd = -1;
  struct stat st {};
  if (const std::string bad = OpenLocked(path, dir, &fd, &st); !bad.empty()) return bad;
  RecordPid(fd);
  lock->fd_ = fd;
  if (const std::string bad = CheckKind(dir, kind); !bad.empty()) {
    lock->release();
    return bad;
  }
  return "";
}

std::string TakeFileLock(const std::string& path, OutputLock* lock) {
  lock->release();
  {
    const std::lock_guard<std::mutex> g(RegistryMutex());
    if (Claimed().count("file:" + Canonical(path))) return "";
  }
  const std::string lp = path + ".lock";
  for (int attempt = 0; attempt < 8; ++attempt) {
    int fd = -1;
    struct stat st {};
    struct stat now {};
    if (const std::string bad = OpenLocked(lp, path, &fd, &st); !bad.empty()) return bad;
    // The holder before us may have removed the name after we opened it.
    if (::lstat(lp.c_str(), &now) != 0 || now.st_ino != st.st_ino || now.st_dev != st.st_dev) {
      ::close(fd);
      continue;
    }
    RecordPid(fd);
    lock->fd_ = fd;
    lock->remove_ = lp;
    return "";
  }
  return "cannot lock " + path + ": " + lp + " keeps changing";
}

std::string LockOutputDir(const std::string& dir, const std::string& kind) {
  const std::string key = Canonical(dir);
  if (std::string refusal; HeldHere(key, dir, kind, &refusal)) return refusal;
  auto held = std::make_unique<OutputLock>();  // held to the end of the process
  if (std::string bad = TakeOutputLock(dir, kind, held.get()); !bad.empty()) return bad;
  const std::lock_guard<std::mutex> g(RegistryMutex());
  Held().push_back(std::move(held));
  Claimed()[key] = kind;
  return "";
}

std::string LockOutputFile(const std::string& path) {
  const std::string key = "file:" + Canonical(path);
  {
    const std::lock_guard<std::mutex> g(RegistryMutex());
    if (Claimed().count(key)) return "";
  }
  auto held = std::make_unique<OutputLock>();  // held to the end of the process
  if (std::string bad = TakeFileLock(path, held.get()); !bad.empty()) return bad;
  const std::lock_guard<std::mutex> g(RegistryMutex());
  Held().push_back(std::move(held));
  Claimed()[key] = "";
  return "";
}

void Publication::stage(const std::string& temporary, const std::string& final_name) {
  staged_.emplace_back(temporary, final_name);
}

void Publication::retire(const std::string& final_name) { retired_.push_back(final_name); }

void Publication::append(Publication&& other) {
  staged_.insert(staged_.end(), other.staged_.begin(), other.staged_.end());
  retired_.insert(retired_.end(), other.retired_.begin(), other.retired_.end());
  other.staged_.clear();
  other.retired_.clear();
}

void Publication::publish() {
  sigset_t hold, old;
  sigemptyset(&hold);
  for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGQUIT}) sigaddset(&hold, sig);
  pthread_sigmask(SIG_BLOCK, &hold, &old);
  std::string error;
  std::set<std::string> published;
  for (const auto& [tmp, final_name] : staged_) {
    if (std::rename(tmp.c_str(), final_name.c_str()) != 0) {
      error = "cannot write " + final_name + ": cannot rename " + tmp + ": " + Why(errno);
      break;
    }
    published.insert(final_name);
  }
  if (error.empty())
    for (const std::string& f : retired_)
      if (!published.count(f)) ::unlink(f.c_str());
  staged_.clear();
  retired_.clear();
  pthread_sigmask(SIG_SETMASK, &old, nullptr);  // a signal that came meanwhile is delivered now
  if (!error.empty()) throw WriteError(error);
}

CsvLog::CsvLog(const std::string& path, const std::vector<std::string>& columns)
    : path_(path), file_(path), ncols_(columns.size()) {
  for (size_t i = 0; i < columns.size(); ++i) (buf_ += i ? "," : "") += columns[i];
  buf_ += '\n';
}

CsvLog::~CsvLog() {
  // An unclosed log stays as .partial, with every row it was given: not a complete result.
  if (!closed_) {
    try {
      spill();
    } catch (const std::exception&) {
    }
  }
}

void CsvLog::spill() {
  file_.write(buf_);
  buf_.clear();
}

void CsvLog::row(const std::vector<double>& values) {
  if (values.size() != ncols_)
    throw std::logic_error("csv row has " + std::to_string(values.size()) + " values, header has " +
                           std::to_string(ncols_));
  // Each value as printf's %.9g writes it, the form the stream with
  // setprecision(9) wrote; about a tenth of the stream's cost, which was
  // 40% of a 4-vehicle `raven run`.
  for (size_t i = 0; i < values.size(); ++i) {
    if (i) buf_ += ',';
    AppendSignificant(buf_, values[i], 9);
  }
  buf_ += '\n';
  ++rows_;
  if (buf_.size() > (1 << 16)) spill();
}

void CsvLog::close() {
  if (closed_) return;
  closed_ = true;
  spill();
  file_.commit();
}

std::string CsvLog::finish() {
  closed_ = true;
  spill();
  return file_.close();
}

void WriteTextAtomic(const std::string& path, const std::string& text) {
  AtomicFile f(path);
  f.write(text);
  f.commit();
}

void WriteJsonAtomic(const std::string& path, const nlohmann::json& j) {
  // A string that is not UTF-8 (a Latin-1 path) shows as U+FFFD: the JSON stays valid and is written.
  WriteTextAtomic(path, j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
}

std::optional<nlohmann::json> ReadJsonObject(const std::string& path, std::string* why) {
  namespace fs = std::filesystem;
  auto fail = [&](const std::string& w) -> std::optional<nlohmann::json> {
    if (why) *why = path + " " + w;
    return std::nullopt;
  };
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) return fail("is missing");
  if (!fs::is_regular_file(st)) return fail("is not a regular file");
  const auto size = fs::file_size(path, ec);
  if (ec) return fail("cannot be read");
  if (size > kMaxJsonFileBytes)
    return fail("is " + std::to_string(size) + " bytes, more than the " + std::to_string(kMaxJsonFileBytes) +
                " raven reads back");
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail("cannot be read");
  std::string text(static_cast<size_t>(size), '\0');
  in.read(text.data(), static_cast<std::streamsize>(size));
  text.resize(static_cast<size_t>(in.gcount()));
  try {
    nlohmann::json j = nlohmann::json::parse(text);
    if (!j.is_object()) return fail("is not a JSON object");
    return j;
  } catch (const std::exception& e) {
    return fail("does not parse (" + std::string(e.what()) + "): it is cut short or damaged");
  }
}

std::string CheckWritableFile(const std::string& path, const std::string& what) {
  namespace fs = std::filesystem;
  const fs::path p(path);
  if (p.filename().empty()) return what + ": '" + path + "' names a folder, not a file";
  std::error_code ec;
  if (fs::is_directory(p, ec)) return what + ": '" + path + "' is a folder";
  const fs::path dir = p.parent_path().empty() ? fs::path(".") : p.parent_path();
  fs::create_directories(dir, ec);
  if (ec) return what + ": cannot create folder '" + dir.string() + "' for '" + path + "': " + ec.message();
  try {
    AtomicFile probe(path);  // created afresh at path.partial, never through a link there
  } catch (const std::exception&) {
    return what + ": cannot write '" + path + "'";
  }
  fs::remove(path + ".partial", ec);
  return "";
}

std::string CheckWritableDir(const std::string& dir, const std::string& what) {
  namespace fs = std::filesystem;
  if (std::string bad = RefuseLinkedFolder(dir); !bad.empty()) return what + ": " + bad;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    return what + ": cannot create folder '" + dir + "'" + (ec ? ": " + ec.message() : "");
  return CheckWritableFile((fs::path(dir) / ".raven_write_test").string(), what);
}

void StateHasher::add(double v) {
  unsigned char b[sizeof(double)];
  std::memcpy(b, &v, sizeof v);
  for (unsigned char c : b) h_ = (h_ ^ c) * 1099511628211ULL;
}

std::string StateHasher::hex() const {
  std::ostringstream s;
  s << std::hex << std::setw(16) << std::setfill('0') << h_;
  return s.str();
}

}  // namespace raven::engine
