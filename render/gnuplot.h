// gnuplot for the figures (plot.h, plot_f16.h, plot_sweep.h, and the
// analyses of worlds/experiments): its string literals, the paths it can be
// given, and its runs, one child process per script (engine/process.h).
#pragma once

#include <string>
#include <vector>

namespace raven::render {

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
std::vector<std::string> RunGnuplotScripts(const std::string& gnuplot, const std::vector<std::string>& scripts,
                                           int jobs);

// A figure gnuplot writes itself goes through the write-then-rename rule of
// every output (engine/log.h): `set output` names FigureOutput(file)
// (file.partial, created afresh: an entry there, a link included, is
// removed, never written through), and CommitFigureOutput(file) renames it
// over `file` once complete (a PNG ends in IEND, an SVG in </svg>; else it
// throws naming `file`). A link at `file` is replaced, never written through.
std::string FigureOutput(const std::string& file);
void CommitFigureOutput(const std::string& file);

}  // namespace raven::render
