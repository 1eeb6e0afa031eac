#include "worlds/experiments/data_paths.h"

namespace raven::worlds {

std::string BuiltinWorldsDir() { return RAVEN_WORLDS_DIR; }
std::string F16TunedDir() { return RAVEN_F16_TUNED_DIR; }

}  // namespace raven::worlds
