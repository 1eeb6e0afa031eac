#include "vehicles/failures.h"

#include <cmath>

namespace raven::vehicles {

FailureSchedule MakeFailureSchedule(const std::vector<FailureSpec>& failures) {
  FailureSchedule schedule;
  schedule.reserve(failures.size());
  for (const FailureSpec& f : failures) {
    const bool by_phase = !std::isnan(f.phase_rad);
    schedule.push_back(ScheduledFailure{f, FailureStatus{by_phase, by_phase ? INFINITY : f.time_s}});
  }
  return schedule;
}

void Trigger(ScheduledFailure& f, double t_s) {
  f.status.pending = false;
  f.status.onset_s = t_s;
}

bool ApplyFailures(const FailureSchedule& schedule, int vehicle, double t_s, RotorSetState& s) {
  bool any = false;
  s.lambda.setOnes();
  for (const ScheduledFailure& f : schedule) {
    if (f.spec.vehicle != vehicle || f.status.pending || t_s < f.status.onset_s) continue;
    const double since = t_s - f.status.onset_s;
    if (f.spec.period_s > 0 && std::fmod(since, f.spec.period_s) >= f.spec.on_s) continue;  // its healthy part
    any = true;
    const double lambda = f.spec.ramp_s > 0 && since < f.spec.ramp_s
                              ? 1.0 - (1.0 - f.spec.lambda) * (since / f.spec.ramp_s)
                              : f.spec.lambda;
    if (f.spec.rotor < 0)
      s.lambda *= lambda;
    else
      s.lambda[f.spec.rotor] *= lambda;
  }
  return any;
}

bool ApplyFailures(const std::vector<FailureSpec>& failures, int vehicle, double t_s, RotorSetState& s) {
  return ApplyFailures(MakeFailureSchedule(failures), vehicle, t_s, s);
}

}  // namespace raven::vehicles
