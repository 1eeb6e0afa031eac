#include "engine/process.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

extern char** environ;

namespace raven::engine {

ChildProcess StartProcess(const std::vector<std::string>& argv, const std::string& log, bool stdin_pipe,
                          ChildStderr err) {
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
  if (err == ChildStderr::kToLog) posix_spawn_file_actions_adddup2(&fa, 1, 2);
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

int WaitProcessStatus(ChildProcess& child) {
  if (child.in) {
    std::fclose(child.in);
    child.in = nullptr;
  }
  if (child.pid < 0) return -1;
  int status = 0;
  while (waitpid(child.pid, &status, 0) < 0)
    if (errno != EINTR) return -1;
  child.pid = -1;
  return status;
}

int WaitProcess(ChildProcess& child) {
  const int status = WaitProcessStatus(child);
  if (status == -1) return -1;
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return WIFSIGNALED(status) ? 128 + WTERMSIG(status) : -1;
}

int RunProcess(const std::vector<std::string>& argv, const std::string& log) {
  ChildProcess c = StartProcess(argv, log, false);
  return WaitProcess(c);
}

}  // namespace raven::engine
