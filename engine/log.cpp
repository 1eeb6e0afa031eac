#include "engine/log.h"
#include "engine/format.h"

#include <charconv>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <filesystem>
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

void AtomicFile::commit() {
  if (fd_ < 0) throw std::logic_error("AtomicFile::commit twice: " + path_);
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) throw WriteError("cannot write " + path_ + ": " + Why(errno));
  if (std::rename(tmp_.c_str(), path_.c_str()) != 0)
    throw WriteError("cannot write " + path_ + ": cannot rename " + tmp_ + ": " + Why(errno));
}

std::string LockOutputDir(const std::string& dir) {
  namespace fs = std::filesystem;
  static std::mutex mu;
  static std::set<std::string> held;  // the folders this process holds; their descriptors stay open
  std::error_code ec;
  fs::path key = fs::weakly_canonical(fs::path(dir), ec);
  if (ec) key = fs::absolute(fs::path(dir), ec);
  const std::lock_guard<std::mutex> lock(mu);
  if (held.count(key.string())) return "";
  const std::string path = (fs::path(dir) / ".raven.lock").string();
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd < 0) return "cannot lock " + dir + ": " + path + ": " + Why(errno);
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    std::string pid;
    if (err == EWOULDBLOCK) {
      char b[32] = {};
      const ssize_t n = ::pread(fd, b, sizeof b - 1, 0);
      for (ssize_t i = 0; i < n && b[i] >= '0' && b[i] <= '9'; ++i) pid += b[i];
    }
    ::close(fd);
    if (err != EWOULDBLOCK) return "cannot lock " + dir + ": " + path + ": " + Why(err);
    return dir + " is being written by another raven (pid " + (pid.empty() ? "unknown" : pid) + ")";
  }
  // The pid is for the refusal's message only: on a full disk the lock holds without it.
  const std::string me = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd, 0) == 0 && ::pwrite(fd, me.data(), me.size(), 0) != static_cast<ssize_t>(me.size()))
    (void)::ftruncate(fd, 0);
  held.insert(key.string());
  return "";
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

void WriteTextAtomic(const std::string& path, const std::string& text) {
  AtomicFile f(path);
  f.write(text);
  f.commit();
}

void WriteJsonAtomic(const std::string& path, const nlohmann::json& j) { WriteTextAtomic(path, j.dump(2) + "\n"); }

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
