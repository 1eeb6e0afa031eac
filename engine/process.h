// Child processes started with an argument vector by posix_spawn, never
// through a shell: no file name or label can reach an interpreter as code.
// gnuplot for the figures and ffmpeg for the videos (render/), this binary
// itself for `raven bench` (worlds/experiments/bench.cpp).
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include <sys/types.h>

namespace raven::engine {

struct ChildProcess {
  pid_t pid = -1;
  FILE* in = nullptr;  // the child's stdin, when asked for
};

// Where a child's stderr goes: into the log with its stdout, or wherever
// this process's own stderr goes.
enum class ChildStderr { kToLog, kInherited };

// Starts argv[0] (looked up on PATH when it has no '/') with arguments
// argv[1..]; its stdout (and with ChildStderr::kToLog its stderr) goes to
// `log`, created afresh. With `stdin_pipe`, `in` writes the child's stdin.
// Throws std::runtime_error naming the program when it cannot be started.
ChildProcess StartProcess(const std::vector<std::string>& argv, const std::string& log, bool stdin_pipe,
                          ChildStderr err = ChildStderr::kToLog);

// Closes the child's stdin (if open) and waits for it: how it ended, the
// status waitpid(2) gives (WIFEXITED, WEXITSTATUS, ...), or -1 when there is
// no child to wait for.
int WaitProcessStatus(ChildProcess& child);
// WaitProcessStatus as one number: the exit status, or 128 + the signal
// that ended it (-1: no child).
int WaitProcess(ChildProcess& child);

// StartProcess then WaitProcess.
int RunProcess(const std::vector<std::string>& argv, const std::string& log);

}  // namespace raven::engine
