// The figures gnuplot writes itself (PNG, SVG) go through the same
// write-then-rename rule as every other output (engine/log.h): gnuplot is
// told to write FILE.partial, created afresh here (an entry already there, a
// link included, is removed, never written through), and CommitFigure
// renames it into place only when it is complete. Private to raven_render.
#pragma once

#include <string>

namespace raven::render::internal {

// The name to give gnuplot's `set output` for `file`: file.partial, with any
// entry already at that name removed.
std::string FigureTemp(const std::string& file);

// Renames file.partial to `file` if it is complete (a PNG ends in its IEND
// chunk, an SVG in </svg>); else throws engine::WriteError naming `file`
// (gnuplot can exit 0 with a cut-off file on a full disk).
void CommitFigure(const std::string& file);

}  // namespace raven::render::internal
