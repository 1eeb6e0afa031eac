// The fault-tolerant inner loop (`controller.type: ftc`): the relaxed-hover
// controller of Mueller and D'Andrea (ICRA 2014, IJRR 2016) for a vehicle
// that has lost a rotor. Until the failure it flies another law (`before`,
// the baseline by default); when a failure leaves a rotor unable to hold the
// heading (lambda < 1 / (T/W), vehicles/PHYSICS.md) the loop takes over:
// it gives up yaw, lets the vehicle spin at the relaxed hover's rate
// (vehicles/relaxed_hover.h) and controls only the direction of the thrust.
//
// Reduced attitude (their "primary axis"): n, a world direction in the body
// frame, here the desired thrust direction n_des_W of the outer loop seen
// from the body, n_B = R^T n_des_W, whose kinematics are n_B' = n_B x w
// (a world-fixed vector seen from a turning body). About the relaxed hover
// (w = (p, q, r) constant, n_B = n) the state s = (dp, dq, dn_x, dn_y) obeys
// a linear time-invariant system in the body frame, the linearisation of
// Euler's equations with the rotors' gyroscopic torque and the rotor drag
// (their linearised attitude dynamics about the relaxed hover), with inputs
// the thrust changes of the remaining rotors that leave their sum unchanged
// (the sum is the outer loop's). Here the linearisation is taken
// numerically from Raven's own terms (vehicles/relaxed_hover.h), with the
// motors' lag appended, and an LQR designed on it; the loop delay is
// covered as the baseline covers it, by acting on the state predicted one
// delay ahead from the inputs already sent (finite-spectrum assignment).
// The yaw rate is left to the air (it settles at the relaxed hover's); the
// gains are scheduled on the measured yaw rate (a grid from 0.2 to 1.25
// times the relaxed hover's), so the loop also holds the vehicle while it spins up.
//
// Outer loop: position and altitude errors (PID) give a desired
// acceleration a; the thrust direction is n_des_W = (a + g e_z) / |.| and
// the remaining rotors' thrusts are the relaxed hover's scaled by
// |a + g e_z| / g, within T_max less a reserve for the attitude loop.
// Landing (`land_after`): from that long after the takeover the altitude
// command descends at `land_rate` to the floor; within 5 cm of it, the
// motors go off and the vehicle has landed.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "vehicles/quadrotor.h"
#include "vehicles/relaxed_hover.h"

namespace raven::vehicles {

struct FtcConfig {
  bool enabled = false;             // the loop is `ftc`: it takes over on a failure
  std::string before = "baseline";  // the law flown until then
  // What starts the takeover: `known`, the failure itself when it happens
  // (the simulation tells the loop); `estimate`, the loop's own detection
  // from its measurements (FtcDetector below), told of nothing.
  std::string takeover = "known";
  double land_after_s = NAN;   // after the takeover, start landing [s]; NaN: hold
  double land_rate_mps = 0.2;  // descent rate of the landing [m/s]
  double reserve = 0.1;        // fraction of T_max kept for the attitude loop [-]
};

// The compiled loop about one relaxed hover.
struct FtcModel {
  FtcConfig config;
  RotorSetModel rotors;
  RelaxedHover hover;
  double dT = 0.01;
  int p = 0;                   // loop delay in controller steps
  Eigen::MatrixXd B_u;         // 4 x k: attitude inputs to thrust changes (zero sum)
  std::vector<double> r_grid;  // yaw rates the gains are designed at [rad/s]
  // Per grid point: the LQR gain on (dp, dq, dn_x, dn_y) and, with the
  // motors' lag, the attitude inputs the motors make; and the predictor's
  // discrete plant, whose state is (dp, dq, dn_x, dn_y) and every rotor's
  // thrust deviation from the relaxed hover's (with the lag), whose input is
  // every rotor's commanded deviation.
  std::vector<Eigen::MatrixXd> Phi, Gam, K;
  Eigen::MatrixXd B_pinv;                           // k x 4: the attitude inputs in a set of thrust deviations
  double kp_xy = 0.64, kd_xy = 1.28, ki_xy = 0.05;  // [1/s^2], [1/s], [1/s^3]
  double kp_z = 2.25, kd_z = 2.4, ki_z = 0.5;
  double max_tilt_rad = 0.3;  // of the commanded thrust direction from the spin axis [rad]
};

struct FtcState {
  double t_engaged_s = NAN;
  long k = 0;
  Eigen::MatrixXd c_buf;                             // 4 x (p+1): thrust commands sent, less the relaxed hover's [N]
  Vec4 T_dev = Vec4::Zero();                         // the motors' modelled thrusts, less the relaxed hover's [N]
  Eigen::Vector4d s_pred = Eigen::Vector4d::Zero();  // (dp, dq, dn_x, dn_y) predicted one delay ahead
  Eigen::Vector4d s_meas = Eigen::Vector4d::Zero();  // (dp, dq, dn_x, dn_y) measured at the last step
  Eigen::Vector2d int_xy = Eigen::Vector2d::Zero();  // [m s]
  double int_z = 0.0;                                // [m s]
  double z_land_cmd = NAN;                           // the landing's altitude command [m]
  bool landed = false;                               // the motors are off on the floor
  bool landed_reported = false;                      // the simulation has told of it
};

// The takeover from the estimate (`takeover: estimate`): a per-rotor
// effectiveness estimate from the commanded against the measured angular
// acceleration. The loop models the thrusts its rotors make from the
// commands it sent (the loop delay, the onboard stabilisation from the
// measured rates and attitude, the motors' lag and limits) and predicts the
// body rates one controller step ahead with Raven's rotor and rigid-body
// terms (AngularAcceleration, no aerodynamics). A rotor k that makes only
// lambda_k of its thrust T_k leaves an angular acceleration residual
// -(1 - lambda_k) T_k d_k, d_k the angular acceleration of one newton on
// rotor k (its moment arm in roll and pitch, its drag torque in yaw): the
// residual's projection on each d_k is that rotor's thrust deficit, and lambda_hat_k = 1 - deficit_k / T_k. The
// decision is the known takeover's own rule (LostRotors): lambda_hat_k < 1 / (T/W), where the vehicle cannot hold its
// heading, for kDetectDwell consecutive samples. The rotor so decided is the lost one the relaxed hover is computed
// for. Every ftc loop keeps one (PredictFtcDetector) for the commands it sent and its model of the motors, which the
// predictor carries on from at the takeover (MakeFtcState); only `takeover: estimate` reads its decision.
struct FtcDetector {
  Eigen::MatrixXd sent;                              // 4 x (p+1): thrust commands issued [N]
  Vec4 T_hat = Vec4::Zero();                         // the thrusts the motors make, modelled [N]
  Eigen::Vector3d w_pred = Eigen::Vector3d::Zero();  // the body rates predicted for this sample [rad/s]
  Vec4 deficit_N = Vec4::Zero();                     // per rotor, at the last sample [N]
  Vec4 lambda_hat = Vec4::Ones();                    // per rotor [-]
  Vec4 T_mean = Vec4::Zero();                        // the modelled thrust over the last step [N]
  long k = 0;                                        // commands sent
  int below = 0;                                     // consecutive samples under the threshold
  int rotor = -1;                                    // the rotor decided lost (-1: none yet)
  double t_s = NAN;                                  // when [s]
};

// Starts the detector of a loop with controller step dT and loop delay p steps.
FtcDetector MakeFtcDetector(const RotorSetModel& rotors, int p);

// The sample's measurement against the prediction: the per-rotor estimate
// and the decision. Returns true at the sample that decides (d.rotor set).
bool ObserveFtcDetector(const RotorSetModel& rotors, double dT, FtcDetector& d, const Measurement& meas);

// After the law's output: the thrust command issued now (the mix of U) and
// the rates predicted for the next sample.
void PredictFtcDetector(const RotorSetModel& rotors, double dT, FtcDetector& d, const Measurement& meas,
                        const Vec4& command_N);

// Compiles the loop for the rotors `lost` of vehicle `rotors` (aero: its
// coefficients; null has no relaxed hover). Returns null with `why` set if
// the vehicle has no feasible relaxed hover.
std::shared_ptr<const FtcModel> CompileFtc(const FtcConfig& c, const RotorSetModel& rotors,
                                           const AeroCoefficients* aero, const std::array<bool, 4>& lost,
                                           double controller_dt_s, double loop_delay_s, std::string* why);

// The rotors a failure leaves unable to hold the heading: lambda < 1 / (T/W).
std::array<bool, 4> LostRotors(const RotorSetModel& rotors, const Vec4& lambda);

// The loop's state at the takeover; `before` (may be null): the commands
// the law before it sent in the last delay and its model of the motors,
// which the predictor carries on from.
FtcState MakeFtcState(const FtcModel& m, double t_s, const FtcDetector* before);

// One control step: U = (U1, U2, U3, U4) whose exact mix is the rotor
// thrusts the loop wants (the lost rotors and any the relaxed hover stops at 0).
Vec4 UpdateFtc(const FtcModel& m, FtcState& s, const Measurement& meas, const Eigen::Vector4d& command,
               const Eigen::Vector2d& command_velocity_W, double t_s);

// The linearised attitude dynamics about the relaxed hover at yaw rate r:
// s' = A s + B u, s = (dp, dq, dn_x, dn_y), u the attitude inputs (B_u).
void LinearisedAttitude(const RotorSetModel& rotors, const AeroCoefficients* aero, const RelaxedHover& h,
                        const Eigen::MatrixXd& B_u, double r, Eigen::MatrixXd& A, Eigen::MatrixXd& B);

}  // namespace raven::vehicles
