#include "render/process.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>

extern char** environ;

namespace raven::render {

ChildProcess StartProcess(const std::vector<std::string>& argv, const std::string& log, bool stdin_pipe) {
  if (argv.empty()) throw std::runtime_error("no program to start");
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  int fds[2] = {-1, -1};
  if (stdin_pipe) {
    if (pipe2(fds, O_CLOEXEC) != 0) {
      posix_spawn_file_actions_destroy(&fa);
      throw std::runtime_error("cannot start " + argv[0] + ": " + std::strerror(errno));
    }
    posix_spawn_file_actions_adddup2(&fa, fds[0], 0);
  }
  // The log is created afresh: an entry already at its name (a link
  // included) is removed first and never written through.
  unlink(log.c_str());
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  ChildProcess c;
  const int rc = argv[0].find('/') == std::string::npos
                     ? posix_spawnp(&c.pid, argv[0].c_str(), &fa, nullptr, args.data(), environ)
                     : posix_spawn(&c.pid, argv[0].c_str(), &fa, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (stdin_pipe) close(fds[0]);
  if (rc != 0) {
    if (stdin_pipe) close(fds[1]);
    throw std::runtime_error("cannot start " + argv[0] + ": " + std::strerror(rc));
  }
  if (stdin_pipe) c.in = fdopen(fds[1], "w");
  return c;
}

int WaitProcess(ChildProcess& child) {
  if (child.in) {
    std::fclose(child.in);
    child.in = nullptr;
  }
  if (child.pid < 0) return -1;
  int status = 0;
  while (waitpid(child.pid, &status, 0) < 0)
    if (errno != EINTR) return -1;
  child.pid = -1;
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return WIFSIGNALED(status) ? 128 + WTERMSIG(status) : -1;
}

int RunProcess(const std::vector<std::string>& argv, const std::string& log) {
  ChildProcess c = StartProcess(argv, log, false);
  return WaitProcess(c);
}

std::string GnuplotString(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'') q += "''";
    else if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) q += ' ';
    else q += c;
  }
  return q + "'";
}

void CheckPlainPath(const std::string& path) {
  for (size_t i = 0; i < path.size(); ++i)
    if (static_cast<unsigned char>(path[i]) < 0x20 || path[i] == 0x7f)
      throw std::runtime_error("the path '" + path.substr(0, i) +
                               "...' holds a control character (a line break or a tab); figures need a plain path");
}

void RunGnuplotScript(const std::string& gnuplot, const std::string& script) {
  CheckPlainPath(script);
  const std::string log = script + ".log";
  if (RunProcess({gnuplot, script}, log) != 0) {
    std::ifstream in(log);
    std::string line, first;
    while (std::getline(in, line))
      if (line.find("rror") != std::string::npos || line.find("not found") != std::string::npos) {
        first = line;
        break;
      }
    throw std::runtime_error("gnuplot failed on " + script + (first.empty() ? " (see " + log + ")" : ": " + first));
  }
  std::error_code ec;
  std::filesystem::remove(log, ec);
}

}  // namespace raven::render
