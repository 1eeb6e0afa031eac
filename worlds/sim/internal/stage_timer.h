// StageTimer: the wall time of each stage of Simulation::step(), for
// StepProfile. Internal: included by worlds/sim/ only.
#pragma once

#include <chrono>

#include "worlds/sim/simulation.h"

namespace raven::worlds::internal {

// Laps of one step into a StepProfile (null: off). It reads the clock only:
// it changes nothing a step computes.
class StageTimer {
 public:
  explicit StageTimer(StepProfile* p) : p_(p) {
    if (p_) t0_ = Clock::now();
  }
  // Adds the time since the last lap to p->*part.
  void lap(double StepProfile::*part) {
    if (!p_) return;
    const Clock::time_point t1 = Clock::now();
    p_->*part += std::chrono::duration<double>(t1 - t0_).count();
    t0_ = t1;
  }
  // Counts one more p->*what.
  void count(long long StepProfile::*what) {
    if (p_) ++(p_->*what);
  }

 private:
  using Clock = std::chrono::steady_clock;
  StepProfile* p_;
  Clock::time_point t0_;
};

}  // namespace raven::worlds::internal
