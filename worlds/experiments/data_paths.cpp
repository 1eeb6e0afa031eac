#include "worlds/experiments/data_paths.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <vector>

// RAVEN_BIN_TO_DATA: the installed data folder relative to the installed
// executable's folder ("../share/raven"), set by worlds/experiments/CMakeLists.txt.
#ifndef RAVEN_BIN_TO_DATA
#define RAVEN_BIN_TO_DATA "../share/raven"
#endif

namespace raven::worlds {
namespace fs = std::filesystem;
namespace {

constexpr const char* kWorlds = "worlds";
constexpr const char* kTuned = "worlds/experiments/f16/tuned";
constexpr const char* kBuildTreeFile = "raven-data-dir.txt";

bool IsDataDir(const fs::path& d) {
  std::error_code ec;
  return !d.empty() && fs::is_directory(d / kWorlds, ec) && fs::is_directory(d / kTuned, ec);
}

// The running executable's folder, or empty when the system does not say.
fs::path ExeDir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe.parent_path();
}

// The first line of `file`, or empty.
std::string FirstLine(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
  return line;
}

}  // namespace

DataDir FindDataDir() {
  if (const char* env = std::getenv("RAVEN_DATA_DIR"); env && *env) {
    if (!IsDataDir(env))
      throw std::runtime_error(std::string("RAVEN_DATA_DIR=") + env + " is not a Raven data folder (it needs " +
                               kWorlds + "/ and " + kTuned + "/)");
    return {fs::path(env).lexically_normal().string(), "RAVEN_DATA_DIR"};
  }
  std::vector<std::string> looked{"$RAVEN_DATA_DIR (unset)"};
  if (const fs::path exe_dir = ExeDir(); !exe_dir.empty()) {
    const fs::path installed = (exe_dir / RAVEN_BIN_TO_DATA).lexically_normal();
    if (IsDataDir(installed)) return {installed.string(), "installed"};
    looked.push_back(installed.string());
    const fs::path marker = exe_dir / kBuildTreeFile;
    const std::string named = FirstLine(marker);
    if (!named.empty() && IsDataDir(named)) return {fs::path(named).lexically_normal().string(), "build tree"};
    looked.push_back(named.empty() ? marker.string() : named + " (named by " + marker.string() + ")");
  }
  std::string where;
  for (const auto& l : looked) where += (where.empty() ? "" : ", ") + l;
  throw std::runtime_error("no Raven data folder (built-in worlds, F-16 tuned parameters): looked in " + where +
                           "; set RAVEN_DATA_DIR to an installed share/raven or a source checkout");
}

std::string DescribeDataDir() {
  try {
    const DataDir d = FindDataDir();
    return "data: " + d.path + " (" + d.how + ")";
  } catch (const std::exception& e) {
    return std::string("data: none: ") + e.what();
  }
}

std::string BuiltinWorldsDir() { return (fs::path(FindDataDir().path) / kWorlds).string(); }
std::string F16TunedDir() { return (fs::path(FindDataDir().path) / kTuned).string(); }

}  // namespace raven::worlds
