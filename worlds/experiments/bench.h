// `raven bench`: the performance harness (worlds/PERFORMANCE.md).
// Physics-only stepping of N free bodies (the floor a Bullet-based simulator
// cannot beat), Raven's full mission step for N vehicles, their ratio, the
// cost of each part of a step, every inner-loop law, a small sweep on one
// thread and on all cores, resident memory, rendering with encoding, and the
// workloads of the peers in ../shared/docs/peers.md. Every figure is the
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
