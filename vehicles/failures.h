// The rotor failures of a run: what a scenario asks for (FailureSpec), the
// schedule that tracks when each takes effect during a run (FailureSchedule),
// and their application to a rotor set's effectiveness (ApplyFailures).
// The simulation decides when a phase failure triggers
// (worlds/sim/failures.cpp); this file says what a failure does.
#pragma once

#include <limits>
#include <vector>

#include "vehicles/rotor.h"

namespace raven::vehicles {

// Loss of effectiveness: from `time_s` on (or from when the formation phase
// crosses `phase_rad`, if set), rotor `rotor` (0-3, or -1 for all) of vehicle
// `vehicle` keeps only `lambda` of its thrust.
struct FailureSpec {
  int vehicle = 0;
  int rotor = -1;                                               // 0..3 (rotor 1..4 in scenario files), -1 = all
  double lambda = 1.0;                                          // remaining effectiveness in (0, 1] [-]
  double time_s = 0.0;                                          // onset time [s]
  double phase_rad = std::numeric_limits<double>::quiet_NaN();  // onset phase [rad], NaN = by time
  // Its profile from the onset: a ramp, the loss growing linearly to
  // 1 - lambda over ramp_s (0: all at once); intermittent (period_s > 0), in
  // effect for the first on_s of every period_s and healthy for the rest.
  double ramp_s = 0.0;    // [s]
  double period_s = 0.0;  // [s], 0: always in effect
  double on_s = 0.0;      // [s], 0 < on_s < period_s when intermittent
};

// Where one failure stands in a run.
struct FailureStatus {
  bool pending = false;  // a phase failure whose phase has not been crossed yet
  double onset_s = 0.0;  // when it takes effect [s]: time_s, or the phase-crossing time
};

// One failure of a run: its spec as written (never changed) and its status.
struct ScheduledFailure {
  const FailureSpec spec;
  FailureStatus status;
};

// The failures of one run, in the scenario's order.
using FailureSchedule = std::vector<ScheduledFailure>;

// The schedule at the start of a run: time failures wait for their time,
// phase failures are pending until Trigger().
FailureSchedule MakeFailureSchedule(const std::vector<FailureSpec>& failures);

// Phase failure `f` takes effect from t_s on.
void Trigger(ScheduledFailure& f, double t_s);

// Applies every failure of `vehicle` in effect at t_s to s.lambda (the
// product of their effectiveness, each along its profile). Returns true if
// any failure is active (an intermittent one in its off part is not).
bool ApplyFailures(const FailureSchedule& schedule, int vehicle, double t_s, RotorSetState& s);

// The same for specs alone: time failures whose onset has passed (phase
// failures never apply, as nothing triggers them).
bool ApplyFailures(const std::vector<FailureSpec>& failures, int vehicle, double t_s, RotorSetState& s);

}  // namespace raven::vehicles
