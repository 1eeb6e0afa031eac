// Prop-wash (downwash) model: the wake of each rotor as a turbulent round jet
// and the thrust it costs a rotor of another vehicle that sits in it.
#pragma once

namespace raven::vehicles {}  // namespace raven::vehicles
