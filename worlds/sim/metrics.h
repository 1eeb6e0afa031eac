// Figures of merit of a single-vehicle flight, computed after the run from a
// trace sampled at the controller rate: the metrics of thesis chapters 3 and
// 5 (departure radius, return time, altitude drop, error norms before,
// during and after a failure, rise time and overshoot, time at the actuator
// limits, control power at 10 Hz, the health estimate against the truth).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace raven::worlds {

struct TraceSample {
  double t = 0;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();       // position [m]
  Eigen::Vector3d rpy = Eigen::Vector3d::Zero();     // roll, pitch, yaw [rad]
  Eigen::Vector4d cmd = Eigen::Vector4d::Zero();     // x, y, z [m], yaw [rad]
  Eigen::Vector4d U = Eigen::Vector4d::Zero();       // U1..U4 of the commanded thrusts
  bool saturated = false;                            // a rotor command at 0 or T_max
  Eigen::Vector4d lambda = Eigen::Vector4d::Ones();  // true effectiveness
  double lambda_hat = 1.0;                           // the law's collective health estimate
};

struct MetricsOptions {
  double transient_s = 10.0;      // length of the "transient" window after a failure [s]
  double return_radius_m = 0.15;  // "returns within 15 cm" (section 3.6) [m]
  double spectrum_hz = 10.0;      // frequency of the control-power figure (fig. 5-5) [Hz]
};

// Where a flight stopped being a flight: the vehicle down (crashed, or on the
// floor under a flight command: worlds/sim/crashes.cpp) or the run stopped
// by a numerical fault (worlds/sim/watchdog.h). NaN: it did not happen.
struct FlightEnd {
  double down_s = NAN;
  double fault_s = NAN;
};

// Figures of one vehicle; NaN where a figure does not apply (no failure, no
// step) or is absent: a figure over a window [a, b) is not computed on a
// wreck, so it is NaN when the vehicle went down, or the run faulted, before
// b. The windows: "before" [0, t_fail); "transient" and the 10 Hz power
// [t_fail, t_fail + transient_s); everything else after the failure (max
// roll/pitch, departure radius, return time, altitude drop, error after)
// runs to the end of the mission. absent_reason says why.
struct FlightMetrics {
  double failure_time_s = NAN;
  double max_roll_after_deg = NAN, max_pitch_after_deg = NAN;  // |angle| after the failure
  double departure_radius_m = NAN;  // largest horizontal distance from the command after the failure
  double return_time_s = NAN;       // from the failure until within return_radius for good
  double altitude_drop_m = NAN;     // largest (z_cmd - z) after the failure
  double error_before = NAN, error_transient = NAN, error_after = NAN;  // sqrt(integral |e|^2 dt) [m s^0.5]
  double error_total = NAN;
  double rise_up_s = NAN, rise_down_s = NAN;                // mean 10-90% rise time of z steps, up / down
  double overshoot_up_pct = NAN, overshoot_down_pct = NAN;  // mean overshoot of z steps [% of the step]
  double saturated_s = 0;                                   // time with a rotor command at its limit [s]
  double power_10hz = NAN;         // sum over U1..U4 of |DFT|^2 / N at spectrum_hz, after the failure
  double lambda_hat_final = NAN;   // the law's collective health at the end
  double lambda_true_final = NAN;  // the truth: mean of the four rotors' Lambda
  // Why figures are absent: "vehicle down at 16.40 s", "numerical fault at
  // 14.72 s"; "" when none is.
  std::string absent_reason;
};

FlightMetrics ComputeMetrics(const std::vector<TraceSample>& trace, const MetricsOptions& opts = {},
                             const FlightEnd& end = {});
nlohmann::json ToJson(const FlightMetrics& m);

}  // namespace raven::worlds
