#include "engine/schedule.h"

#include "engine/delay_line.h"

namespace raven::engine {

Rate RateFromHz(double hz, double dt_s) {
  if (!(hz > 0)) return Rate{-1};
  const int k = WholeSteps(1.0 / hz, dt_s);
  return Rate{k >= 1 ? k : -1};
}

}  // namespace raven::engine
