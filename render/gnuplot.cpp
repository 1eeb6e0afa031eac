#include "render/gnuplot.h"

#include "render/internal/figure_file.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "engine/process.h"

namespace raven::render {

using engine::ChildProcess;
using engine::StartProcess;
using engine::WaitProcess;

std::string GnuplotString(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'')
      q += "''";
    else if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      q += ' ';
    else
      q += c;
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

std::vector<std::string> RunGnuplotScripts(const std::string& gnuplot, const std::vector<std::string>& scripts,
                                           int jobs) {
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
    if (i >= started)
      errors[i] = start_error;
    else if (status[i] != 0)
      errors[i] = GnuplotFailure(scripts[i], scripts[i] + ".log");  // its log stays, named
    else
      std::filesystem::remove(scripts[i] + ".log", ec);
  }
  return errors;
}

std::string FigureOutput(const std::string& file) { return internal::FigureTemp(file); }
void CommitFigureOutput(const std::string& file) { internal::CommitFigure(file); }

}  // namespace raven::render
