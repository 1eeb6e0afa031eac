// `raven bench`: the performance harness (worlds/PERFORMANCE.md).
// Physics-only stepping of N free bodies (the floor a Bullet-based simulator
// cannot beat), Raven's full mission step for N vehicles, their ratio, the
// cost of each part of a step, what a sweep mission pays before its first
// step (parse, inner-loop design, hover noise, worlds), every inner-loop law,
// a small sweep on one thread and on all cores, resident memory, rendering
// with encoding, the workloads of the peers in worlds/PERFORMANCE.md, and
// (full run only, child processes of this binary) the thesis's sweep of 2880
// missions on all cores and `raven plot` of a 30 s, 3-vehicle run. Every figure is the
// median of several repetitions after a warm-up, with min and max; the
// table carries the load average, and the JSON carries it with every figure.
#pragma once

#include <string>

namespace raven::worlds {

struct BenchArgs {
  bool quick = false;
  std::string out, only, worlds;
  int reps = 3;
};

// Runs the harness and prints its table (and writes --out's JSON). Bad
// options print one line and throw CommandFailed(2).
void RunBench(const BenchArgs& a);

}  // namespace raven::worlds
