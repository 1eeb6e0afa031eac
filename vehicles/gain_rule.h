// The default adaptive gains: the largest fraction of the (3.23) gains whose
// loop keeps a time-delay margin of the world's own delay.
//
// (3.23) sizes the gains for the undelayed design model; under a loop delay
// the same gains can ring or diverge (thesis section 4.1: adaptation lowers
// the time-delay margin as the gain grows). So a law without user gains
// (InnerLoopConfig::gain_rule, the default) carries the largest fraction f of
// the grid 1, 0.3, 0.1, ..., 0.0001 of (3.23) whose loop, flown
// on the design plant of the vehicle (vehicles/inner_loop.h: the rigid body
// (3.2), the onboard stabilisation, the motor lag, the allocator's thrust
// limits) with the world's sensor noise and controller rate, stays stable
// when the true loop delay is twice the world's (the simulated critical
// delay of section 4.2.4 at least 2 tau; a world without a delay, where
// twice zero would leave no margin, at 1 ms, one step of the test plant,
// and at none), its motion capture sampled at the
// world's rate and held between samples, after a command step in x, y and
// z of a tenth of r_max (the largest reference amplitude (3.23) sizes the
// gains for: 0.1 m at the default 1 m; the adaptation's rate grows with
// the error times the regressor, both of which grow with the command, so a
// world that declares larger commands is tested with a larger step), both
// without a failure and after the most severe
// single-rotor loss the vehicle can hold its heading through at that
// thrust-to-weight (lambda = 1.25 / (T/W), within [lambda_bar, 0.9]), and
// after a collective loss of the same lambda on every rotor; each failure
// halved toward 1 until the loop without adaptation flies it (a loss the
// baseline does not fly on this plant tells nothing of the adaptation).
// Where the world's commands step their velocity (InnerLoopConfig::v_max:
// a tour's linear ramps turning a corner, a formation started without a
// ramp), a fourth case flies a command moving out and back at half that
// step, so that the velocity steps, v_max at the turn, saturate the rotors
// as the world's will (a 0.1 m position step saturates nothing, and the
// laws with a prediction-error term diverged on worlds whose first ramp
// did); halved as the failures are until the baseline flies it.
// None passing, the adaptation is off (fraction 0: the law is its baseline).
// `gain_scale` multiplies the rule's result.
//
// "Stable" is measured, not assumed: no non-finite value, roll and pitch
// within 0.5 rad (beyond it the linear model says nothing), position within
// 10 m of the command (not diverged), and, without a failure, the
// model-following error's RMS over the last 4 s at most twice that of 1-5 s
// (the step's error does not grow).
#pragma once

#include <string>

#include "vehicles/inner_loop.h"

namespace raven::vehicles {

struct GainRuleResult {
  double fraction = 1.0;       // of the (3.23) gains
  double test_delay_s = 0;     // the true delay it was flown at
  double test_lambda = 1;      // the failed rotor's effectiveness in the one-rotor case (1: not flown)
  double test_collective = 1;  // every rotor's in the collective case (1: not flown)
  double test_v_step = 0;      // the velocity case's step [m/s] (0: not flown)
  std::string why;             // the first test the next larger fraction failed, or "" (1 passes)
};

// The rule for a compiled loop whose Gamma_theta is the full (3.23) gains
// (its adaptive gains are scaled by the candidates). Cached per process by
// everything the result depends on.
GainRuleResult SafeGainFraction(const InnerLoopModel& full, const NoiseLevels& noise);

// One candidate flown: "" when stable, else why not (the tests above).
// lambda: each rotor's effectiveness from the failure's onset on;
// v_step_mps > 0: the velocity case's command instead of the step.
std::string FlyDesignPlant(const InnerLoopModel& m, const NoiseLevels& noise, double true_delay_s, const Vec4& lambda,
                           double duration_s, double v_step_mps = 0.0);

}  // namespace raven::vehicles
