#include "render/process.h"

#include <algorithm>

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

namespace {

// The one-line reason a gnuplot run failed, from its log.
std::string GnuplotFailure(const std::string& script, const std::string& log) {
  std::ifstream in(log);
  std::string line, first;
  while (std::getline(in, line))
    if (line.find("rror") != std::string::npos || line.find("not found") != std::string::npos) {
      first = line;
      break;
    }
  return "gnuplot failed on " + script + (first.empty() ? " (see " + log + ")" : ": " + first);
}

}  // namespace

void RunGnuplotScript(const std::string& gnuplot, const std::string& script) {
  const std::vector<std::string> e = RunGnuplotScripts(gnuplot, {script}, 1);
  if (!e[0].empty()) throw std::runtime_error(e[0]);
}

std::vector<std::string> RunGnuplotScripts(const std::string& gnuplot, const std::vector<std::string>& scripts, int jobs) {
  for (const auto& s : scripts) CheckPlainPath(s);
  jobs = std::max(1, jobs);
  std::vector<std::pair<size_t, ChildProcess>> running;  // script index, child; oldest first
  std::vector<int> status(scripts.size(), 0);
  std::string start_error;
  size_t started = 0;
  auto wait_oldest = [&] {
    status[running.front().first] = WaitProcess(running.front().second);
    running.erase(running.begin());
  };
  for (size_t i = 0; i < scripts.size() && start_error.empty(); ++i) {
    if (static_cast<int>(running.size()) >= jobs) wait_oldest();
    try {
      running.emplace_back(i, StartProcess({gnuplot, scripts[i]}, scripts[i] + ".log", false));
      started = i + 1;
    } catch (const std::exception& e) {
      start_error = e.what();  // no orphans: the ones running are waited for first
    }
  }
  while (!running.empty()) wait_oldest();
  std::vector<std::string> errors(scripts.size());
  for (size_t i = 0; i < scripts.size(); ++i) {
    std::error_code ec;
    if (i >= started) errors[i] = start_error;
    else if (status[i] != 0) errors[i] = GnuplotFailure(scripts[i], scripts[i] + ".log");  // its log stays, named
    else std::filesystem::remove(scripts[i] + ".log", ec);
  }
  return errors;
}

}  // namespace raven::render
