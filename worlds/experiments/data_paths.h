// Where Raven reads its data: the built-in worlds and the F-16's tuned
// parameters. Compiled in from the source tree.
#pragma once

#include <string>

namespace raven::worlds {

// The folder holding the built-in worlds (circle_pillar.yaml, hover.yaml, ...).
std::string BuiltinWorldsDir();
// The folder holding the F-16's tuned parameters (tau080.json, ...).
std::string F16TunedDir();

}  // namespace raven::worlds
