// The one helper for tests that run the real `raven` binary (Box2D keeps
// one test header for every test): where the binary and the source tree
// are, a scratch folder per test, a command's exit code and output, and the
// check of a one-line error.
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

namespace raven::testing_cli {

// The binary under test: $RAVEN_BIN (ctest sets it), else `raven` on PATH.
inline std::string Bin() {
  const char* b = std::getenv("RAVEN_BIN");
  return b ? b : "raven";
}
// The source tree (worlds/, tests/worlds/invalid/, ...): compiled in by
// tests/CMakeLists.txt, the only way tests find it.
inline std::string Src() { return RAVEN_SOURCE_ROOT; }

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
// The running test's own folder (files wrap it as their own Dir()) (ctest runs tests in parallel processes),
// emptied the first time this process asks for it, kept after that.
inline std::string TestDir(const std::string& prefix = "raven") {
  const std::string d =
      ::testing::TempDir() + "/" + prefix + "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name();
  static std::set<std::string> emptied;
  if (emptied.insert(d).second) std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}
// Writes `text` to dir/name and returns the path.
inline std::string WriteIn(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}
struct Result {
  int code = -1;
  std::string out, err;
};
// Runs `cmd` through the shell with its stdout and stderr captured in `dir`.
inline Result Sh(const std::string& cmd, const std::string& dir) {
  const int status = std::system((cmd + " >'" + dir + "/out.txt' 2>'" + dir + "/err.txt'").c_str());
  Result r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = Slurp(dir + "/out.txt");
  r.err = Slurp(dir + "/err.txt");
  return r;
}
// Runs the binary with `args` (a shell fragment), `env` assignments first.
inline Result RunIn(const std::string& args, const std::string& dir, const std::string& env = "") {
  return Sh(env + (env.empty() ? "" : " ") + "'" + Bin() + "' " + args, dir);
}
// A bad-input rejection: exit 2 and one line that starts with `starts` and
// contains `contains`.
inline void ExpectOneLineError(const Result& r, const std::string& starts, const std::string& contains) {
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_EQ(r.err.rfind(starts, 0), 0u) << r.err;
  EXPECT_NE(r.err.find(contains), std::string::npos) << r.err;
}

}  // namespace raven::testing_cli
