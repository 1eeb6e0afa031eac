#include "engine/delay_line.h"

#include <cmath>

namespace raven::engine {

int WholeSteps(double duration_s, double step_s) {
  if (!(step_s > 0) || !(duration_s >= 0) || !std::isfinite(duration_s)) return -1;
  const double k = duration_s / step_s;
  const double r = std::round(k);
  if (std::abs(k - r) > 1e-9 * std::max(1.0, r)) return -1;
  if (r > 2e9) return -1;
  return static_cast<int>(r);
}

}  // namespace raven::engine
