#pragma once
// How many cores this process may run on, for the work raven spreads over
// them (sweep workers, gnuplot figures, the anti-aliasing filter).

namespace raven::engine {

// The cores this process may run on: its CPU affinity mask
// (sched_getaffinity; what `nproc` prints, so `taskset` and container
// limits count), at least 1.
int CoresAvailable();

}  // namespace raven::engine
