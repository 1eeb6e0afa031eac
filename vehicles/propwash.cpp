#include "vehicles/propwash.h"

namespace raven::vehicles {}  // namespace raven::vehicles
