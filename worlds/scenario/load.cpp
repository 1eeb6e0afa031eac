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

std::string ReadScenarioFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw ScenarioError(path + ":1:1: error: is a folder, not a scenario file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioError(path + ":1:1: error: cannot open the scenario file");
  // Scenario files are a few kB: a huge file is the wrong file, and is
  // refused before it is read.
  const uintmax_t size = std::filesystem::file_size(path, ec);
  if (!ec && size > kMaxScenarioBytes)
    throw ScenarioError(path + ":1:1: error: the file is " + std::to_string(size) +
                        " bytes; a scenario file is at most " + std::to_string(kMaxScenarioBytes) + " bytes");
  // A pipe or a device (/dev/zero, /dev/urandom) has no size to ask: read at
  // most one byte past the limit, never until memory runs out.
  std::string text;
  char buf[1 << 16];
  while (in && text.size() <= kMaxScenarioBytes) {
    in.read(buf, sizeof buf);
    text.append(buf, static_cast<size_t>(in.gcount()));
  }
  if (text.size() > kMaxScenarioBytes)
    throw ScenarioError(path + ":1:1: error: more than " + std::to_string(kMaxScenarioBytes) +
                        " bytes; a scenario file is at most that");
  return text;
}

WorldSpec LoadScenario(const std::string& path, const std::vector<std::string>& overrides) {
  return ParseScenario(ReadScenarioFile(path), path, overrides);
}

}  // namespace raven::worlds
