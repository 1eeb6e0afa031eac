#include "engine/log.h"

#include <filesystem>

#include <cstdio>
#include <cstring>
#include <iomanip>
#include <sstream>
#include <stdexcept>

namespace raven::engine {

CsvLog::CsvLog(const std::string& path, const std::vector<std::string>& columns)
    : path_(path), ncols_(columns.size()) {
  out_.open(path_ + ".partial");
  if (!out_) throw std::runtime_error("cannot write " + path_ + ".partial");
  out_ << std::setprecision(9);
  for (size_t i = 0; i < columns.size(); ++i) out_ << (i ? "," : "") << columns[i];
  out_ << '\n';
}

CsvLog::~CsvLog() {
  // An unclosed log stays as .partial: it is not a complete result.
  if (!closed_) out_.close();
}

void CsvLog::row(const std::vector<double>& values) {
  if (values.size() != ncols_)
    throw std::logic_error("csv row has " + std::to_string(values.size()) + " values, header has " +
                           std::to_string(ncols_));
  for (size_t i = 0; i < values.size(); ++i) out_ << (i ? "," : "") << values[i];
  out_ << '\n';
  ++rows_;
}

void CsvLog::close() {
  if (closed_) return;
  out_.close();
  if (!out_) throw std::runtime_error("error writing " + path_ + ".partial");
  if (std::rename((path_ + ".partial").c_str(), path_.c_str()) != 0)
    throw std::runtime_error("cannot rename " + path_ + ".partial: " + std::strerror(errno));
  closed_ = true;
}

void WriteTextAtomic(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".partial";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + tmp);
    out << text;
    out.flush();
    if (!out) throw std::runtime_error("error writing " + tmp);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw std::runtime_error("cannot rename " + tmp + ": " + std::strerror(errno));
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
  const std::string probe = path + ".partial";
  {
    std::ofstream f(probe, std::ios::binary);
    if (!f) return what + ": cannot write '" + path + "'";
  }
  fs::remove(probe, ec);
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
