// Child processes started with an argument vector, never through a shell:
// no file name or label can reach an interpreter as code (issue 16, item 1).
// gnuplot for the figures, ffmpeg for the videos.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include <sys/types.h>

namespace raven::render {

struct ChildProcess {
  pid_t pid = -1;
  FILE* in = nullptr;  // the child's stdin, when asked for
};

// Starts argv[0] (looked up on PATH when it has no '/') with arguments
// argv[1..]; its stdout and stderr go to `log` (created or truncated). With
// `stdin_pipe`, `in` writes the child's stdin. Throws std::runtime_error
// naming the program when it cannot be started.
ChildProcess StartProcess(const std::vector<std::string>& argv, const std::string& log, bool stdin_pipe);

// Closes the child's stdin (if open) and waits for it: its exit status, or
// 128 + the signal that ended it.
int WaitProcess(ChildProcess& child);

// StartProcess then WaitProcess.
int RunProcess(const std::vector<std::string>& argv, const std::string& log);

// A gnuplot string literal in single quotes: a quote doubled, and control
// characters (a line break would end the command) as spaces. For labels;
// paths with control characters are refused (CheckPlainPath).
std::string GnuplotString(const std::string& s);

// Throws std::runtime_error, one line, when `path` holds a control character
// (it could not be written into a gnuplot script as the same path).
void CheckPlainPath(const std::string& path);

// Runs `gnuplot script` with its output in `script`.log; throws with the
// first error line gnuplot printed when it fails, else removes the log.
void RunGnuplotScript(const std::string& gnuplot, const std::string& script);
// Runs every script, at most `jobs` gnuplot processes at once, and waits
// for all of them: per script "" when it drew, else the one line
// RunGnuplotScript would throw. A figure is one process: independent
// figures draw side by side on the cores.
std::vector<std::string> RunGnuplotScripts(const std::string& gnuplot, const std::vector<std::string>& scripts, int jobs);

}  // namespace raven::render
