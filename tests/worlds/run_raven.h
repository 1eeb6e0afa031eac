// Helpers for tests that run the real `raven` binary: where it and the source
// tree are, a scratch folder per test, and a shell command's exit code and
// output.
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

namespace raven::testing_cli {

inline std::string Bin() {
  const char* b = std::getenv("RAVEN_BIN");
  return b ? b : "raven";
}
inline std::string Src() {
  const char* s = std::getenv("RAVEN_SOURCE_DIR");
  return s ? s : RAVEN_SOURCE_DIR_DEFAULT;
}
inline std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}
inline int Lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}
// An empty folder of the running test's own (ctest runs tests in parallel).
inline std::string Dir(const std::string& prefix) {
  const std::string d = ::testing::TempDir() + "/" + prefix + "_" +
                        ::testing::UnitTest::GetInstance()->current_test_info()->name();
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}
struct Result {
  int code = -1;
  std::string out, err;
};
// Runs `cmd` through the shell with its stdout and stderr captured in `dir`.
inline Result Sh(const std::string& cmd, const std::string& dir) {
  const int status = std::system((cmd + " >" + dir + "/out.txt 2>" + dir + "/err.txt").c_str());
  Result r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = Slurp(dir + "/out.txt");
  r.err = Slurp(dir + "/err.txt");
  return r;
}

}  // namespace raven::testing_cli
