// Where Raven reads its data: the built-in worlds and the F-16's tuned
// parameters. Found at run time, never from a path compiled into the binary.
//
// A data folder holds worlds/*.yaml and worlds/experiments/f16/tuned/: an
// installed <prefix>/share/raven, or a source checkout itself. The first of
// these that exists is used:
//
//   1. $RAVEN_DATA_DIR, when it is set (and then only it: a folder that is not
//      a data folder is an error, not a reason to look elsewhere);
//   2. <the running executable's folder>/../share/raven (CMAKE_INSTALL_BINDIR
//      to CMAKE_INSTALL_DATADIR/raven): an installed raven;
//   3. the folder named by <the running executable's folder>/raven-data-dir.txt:
//      a developer build (CMake writes that file next to build/raven, naming
//      the source tree; it is never installed, so an installed binary cannot
//      fall back on the tree it was built from).
//
// The executable is /proc/self/exe: in a program that is not `raven` (a test,
// a Python module), only $RAVEN_DATA_DIR applies unless that program sits in
// an installed bin/ or beside a raven-data-dir.txt. `raven --version` prints
// the folder in use and which rule found it.
#pragma once

#include <string>

namespace raven::worlds {

struct DataDir {
  std::string path;  // the data folder
  std::string how;   // which rule found it: "RAVEN_DATA_DIR", "installed", "build tree"
};

// The data folder by the rules above; throws std::runtime_error (one line
// naming every place looked in) when there is none.
DataDir FindDataDir();

// One line for `raven --version`: "data: PATH (how)", or why there is none.
std::string DescribeDataDir();

// The folder holding the built-in worlds (circle_pillar.yaml, hover.yaml, ...):
// FindDataDir()/worlds.
std::string BuiltinWorldsDir();
// The folder holding the F-16's tuned parameters (tau080.json, ...):
// FindDataDir()/worlds/experiments/f16/tuned.
std::string F16TunedDir();

}  // namespace raven::worlds
