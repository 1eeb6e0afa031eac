// Reading a scenario file, and the content hash that names its text.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "worlds/scenario/scenario.h"

namespace raven::worlds {

std::string ContentHash(const std::string& text) {
  uint64_t h = 1469598103934665603ULL;  // FNV-1a, 64 bits
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

WorldSpec LoadScenario(const std::string& path, const std::vector<std::string>& overrides) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw ScenarioError(path + ":1:1: error: is a folder, not a scenario file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioError(path + ":1:1: error: cannot open the scenario file");
  // Scenario files are a few kB: a huge file is the wrong file, and is
  // refused before it is read.
  const uintmax_t size = std::filesystem::file_size(path, ec);
  if (!ec && size > kMaxScenarioBytes)
    throw ScenarioError(path + ":1:1: error: the file is " + std::to_string(size) + " bytes; a scenario file is at most " +
                        std::to_string(kMaxScenarioBytes) + " bytes");
  std::stringstream ss;
  ss << in.rdbuf();
  if (ss.str().size() > kMaxScenarioBytes)  // a pipe or a device has no size to ask
    throw ScenarioError(path + ":1:1: error: more than " + std::to_string(kMaxScenarioBytes) +
                        " bytes; a scenario file is at most that");
  return ParseScenario(ss.str(), path, overrides);
}

}  // namespace raven::worlds
