// Multi-rate scheduling on the physics clock: a task with a rate in Hz runs
// every `period_steps` physics steps, the rate being validated to divide the
// physics rate exactly.
#pragma once

namespace raven::engine {

struct Rate {
  int period_steps = 1;  // run every this many physics steps
  bool due(long long step) const { return step % period_steps == 0; }
};

// Rate for `hz` on a clock of `dt_s`; period_steps = -1 if 1/hz is not a
// whole multiple of dt_s.
Rate RateFromHz(double hz, double dt_s);

}  // namespace raven::engine
