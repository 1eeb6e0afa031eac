// The thesis's inner loops on the quadrotor: the design model (3.2) with
// integrated output errors (3.6)-(3.9), an LQR baseline (3.10), and any law
// of the adaptive library (MRAC (3.12)-(3.15), CMRAC (5.1)-(5.3), APC, ...)
// augmenting it. Outputs x, y, z, psi; inputs (dU1, U2, U3, U4).
//
// Extended state x_t (16), in the frame of the commanded heading:
//   [x vx y vy z vz phi p theta q psi r | int e_x, int e_y, int e_z, int e_psi]
// With the predictor (InnerLoopConfig::predictor, the default) the design
// model also carries the motors' first-order lag: four more states w, the
// input the rotors make now (dU1, U2, U3, u4), appended after x_t (20 in
// all), and the laws act on the state predicted one loop delay ahead.
// Regressor [x - x_eq(r), 1] (3.12 in deviation coordinates): 17 entries
// (21 with the predictor), 68 (84) parameters for 4 inputs.
#pragma once

#include <string>

#include <Eigen/Dense>

#include "controllers/adaptive.h"
#include "vehicles/ftc.h"
#include "vehicles/quadrotor.h"

namespace raven::vehicles {

constexpr int kDesignStates = 12;    // x_p of (3.2)
constexpr int kExtendedStates = 16;  // x_t of (3.7)
constexpr int kInputs = 4;
constexpr int kMotorStates = 4;  // w, the lagged input, with the predictor

// The linear hover model (3.2) of a vehicle: x_p' = A_p x_p + B_p u, y = C_p x_p.
struct HoverModel {
  Eigen::MatrixXd A_p, B_p, C_p;  // 12x12, 12x4, 4x12
};
HoverModel LinearHoverModel(const QuadrotorParams& p, double g_mps2);

// The onboard stabilisation as a feedback on x_p in the design inputs'
// units: v = u - K_onb x_p (rate damping and attitude stiffness, section 3.4).
Eigen::MatrixXd OnboardGain(const QuadrotorParams& p);

// The plant the predictor's loop is designed on: the rigid body (3.2), the
// integrated output errors (3.6), and, when the motors lag, the lag itself
// with the onboard stabilisation ahead of it (it acts on the delayed
// command, undelayed, as the vehicle does):
//   x_p' = A_rb x_p + B_p w,  e_I' = C_p x_p - r,  w' = (u(t - tau) - K_onb x_p - w) / tau_m.
// Without the lag, w is the input itself: the 16 states of (3.7) with the
// onboard terms in A, as LinearHoverModel. Returned with tau = 0: the
// predictor, not the law, carries the loop delay.
control::DelayedPlant PredictorDesignPlant(const RotorSetModel& rotors);

// Inner-loop configuration: the law, the LQR weights and the adaptive gains.
struct InnerLoopConfig {
  std::string law = "baseline";  // baseline, mrac, cmrac, apc, bgf, capc, tdr
  // LQR weights on x_t (diagonal) and on u (diagonal).
  Eigen::VectorXd Q = Eigen::VectorXd();  // 16; empty: defaults (inner_loop.cpp)
  Eigen::VectorXd R = Eigen::VectorXd();  // 4; empty: defaults
  // Adaptive gains on the regressor entries: empty = (3.23) times `gain_scale`.
  Eigen::VectorXd gamma = Eigen::VectorXd();  // 17 (regressor length)
  // The default gains (no `gamma`): gain_rule (vehicles/gain_rule.h) picks
  // the largest fraction of (3.23) that keeps the loop stable at twice the
  // world's delay; gain_scale multiplies it. gain_rule false: (3.23) times
  // gain_scale.
  bool gain_rule = true;
  double gain_scale = 1.0;    // multiplies the default gains [-]
  double gamma_Lambda = 0.0;  // Lambda_hat gain (CMRAC family) [-]
  double gamma_c = 1.0;       // indirect-part weight of (5.3) [-]
  double lambda_f = 10.0;     // filter constant of (5.1) [1/s]
  double theta_max = 50.0;    // projection bound per column (3.21) [-]
  // Dead-zone (3.19), "just larger than the maximum noise value present" in
  // each error (section 3.5): `measured` sizes each of the 16 components at
  // dead_zone_margin times the largest |e_j| of a noise-only hover of the
  // design model's closed loop (MeasureHoverErrorNoise); `uniform` puts one
  // value, dead_zone_sigmas times the largest noise sigma, on all of them.
  // The hover's largest errors come from dead_zone_noise when it is set.
  std::string dead_zone = "measured";
  double dead_zone_margin = 1.4;  // measured: dead-zone / largest hover error per component [-]
  // measured: the largest |e_j| of a flown no-failure hover, per component
  // (16; the simulator flies it: worlds/sim/hover_noise.cpp). Empty: the
  // design model's closed loop stands in (MeasureHoverErrorNoise).
  Eigen::VectorXd dead_zone_noise;
  double dead_zone_sigmas = 4.0;  // uniform: dead-zone = this many sigmas of the largest noise level [-]
  // CMRAC's form: `ch5`, (5.1)-(5.3) (Lambda_hat out of the control, the
  // bilinear predictor (5.2), Lambda_hat learning from e_Y alone), or `ch4`,
  // (4.45)-(4.47) (u = Lambda_hat^-1 (...), linear predictor). Only cmrac.
  // Default ch4: measured, the ch. 5 form's Lambda_hat cannot read the loss
  // (its regressor u_f(t - tau) - K_x x_f - theta_hat^T omega_f is the
  // difference between the issued input and the one the estimates would
  // issue now, zero in a steady state), while fig. 5-3 reports CMRAC's
  // estimate approaching the true health (vehicles/INNER_LOOPS.md).
  std::string cmrac_form = "ch4";
  // The reference model of the laws with a delay model: `delayed`, r(t - tau)
  // as (4.33); `undelayed`, r(t) as (3.11); `auto`, (3.11) for CMRAC (section
  // 5.1 names it for the direct part of the quadrotor's CMRAC, as for MRAC)
  // and (4.33) for the chapter-4 laws (APC, CAPC, BGF, TDR).
  std::string reference_model = "auto";
  double calibration_s = 0.0;  // hover calibration of section 3.5 [s]; 0 = off
  bool known_delay = true;     // laws with a delay model use the loop delay (ch. 5)
  // What of the command's motion is fed forward (scenario keys
  // controller.command_velocity and controller.acceleration_feed_forward).
  struct FeedForward {
    // The horizontal velocities of the design state relative to the
    // command's velocity (a moving waypoint's), so that the states, which
    // are errors to the command, and the reference model, whose horizontal
    // reference is 0, are in one frame. false: absolute velocities, as the
    // waypoint-only commands of (6.8) give them.
    bool velocity = true;
    // The command's horizontal acceleration (a slot's centripetal one on the
    // circle) fed forward as the tilt that makes it: the design state's roll
    // and pitch taken relative to that tilt, and the moments the onboard
    // attitude stiffness takes from it added to U2, U3. A vehicle on a
    // moving slot then sits at the design state's equilibrium, as the
    // velocity does for its velocity. false: the loop makes the tilt from
    // its errors and integrators, as waypoint-only commands (6.8) need.
    bool acceleration = false;
  } feed_forward;
  double lambda_bar = 0.2;  // worst effectiveness for (3.23) [-]
  double r_max = 1.0;       // largest reference amplitude for (3.23) [m]
  // The largest step in the command's horizontal velocity the world makes
  // (a tour's corner, a formation started without a ramp), which the gain
  // rule's velocity case flies (vehicles/gain_rule.h) [m/s]. Negative:
  // from the world's commands (worlds::CommandVelocityStep); 0: no case.
  double v_max = -1.0;
  // Adaptation pauses while the allocator cuts the command, and for the
  // loop delay after it: the estimates do not learn from errors the
  // saturated actuators could not correct (thesis section 7).
  bool pause_when_saturated = true;
  // The loop delay compensated by a state predictor (finite-spectrum
  // assignment, Manitius & Olbrot 1979; in discrete time the LQR of the
  // delay-augmented model, whose optimal gain acts on the state predicted
  // one delay ahead from the buffered inputs): the LQR (3.10) and the laws
  // are designed on the undelayed plant with the motor lag
  // (PredictorDesignPlant), and act on x(t + tau) predicted from the
  // measured x(t), the motors' modelled state and the inputs issued in the
  // last tau. false: the laws on the measured state, the delay in the laws
  // with a delay model (APC, CAPC, BGF, TDR, CMRAC's predictor) only.
  bool predictor = true;
  // `ftc` (vehicles/ftc.h): the law above flies until a failure leaves a
  // rotor unable to hold the heading, then the relaxed-hover loop.
  FtcConfig ftc;
};

// Noise levels the dead-zone is sized from, and how often they are sampled.
struct NoiseLevels {
  double position = 0, velocity = 0, attitude = 0, rate = 0;  // 1 sigma
  double sample_s = 0;  // the motion capture's period [s]; 0: every controller step (the gain rule's test)
};

// Constant part: the compiled law over the design model.
struct InnerLoopModel {
  InnerLoopConfig config;
  control::AdaptiveConfig law;
  control::AdaptiveModel model;
  RotorSetModel rotors;
  double dT = 0.01;
  int pause_steps = 1;  // controller steps adaptation stays paused after a saturated command
  // The horizontal errors, velocities and integrals in the frame of the
  // measured heading, where the tilts act on a rigid body. false: in the
  // world frame, for a plant whose tilts act there whatever the heading
  // ((3.2) as written: dynamics linear, linear.frame world).
  bool heading_frame = true;
  // The predictor (config.predictor): n = 16 + n_w design states.
  // The gain rule's result (gain_rule): the fraction of (3.23) carried
  // (before gain_scale), the test flights' true delay, failed rotor and
  // collective loss (1: that case not flown), the velocity case's step (0: not flown), and
  // why the next larger fraction was refused ("" when none was).
  double gain_fraction = 1.0;
  std::string gain_rule_why;
  double gain_test_delay_s = 0.0, gain_test_lambda = 1.0, gain_test_collective = 1.0, gain_test_v_step = 0.0;
  bool predictive = false;
  int n_w = 0;                      // motor-lag states (4 when the motors lag, else 0)
  int p = 0;                        // loop delay in controller steps
  double delay_s = 0.0;             // the loop delay the loop is designed for [s]
  Eigen::MatrixXd Phi, Gam, Gam_r;  // one controller step of the design plant (ZOH): x+ = Phi x + Gam u + Gam_r r
  Eigen::MatrixXd Phi_p;            // Phi^p
  Eigen::MatrixXd G_u;              // n x 4p: [Phi^(p-1) Gam, ..., Gam], on u_(k-p), ..., u_(k-1)
  Eigen::MatrixXd G_r;              // n x 4: sum_i Phi^i Gam_r, the command held over the delay
};

// The closed loop of the design plant with the loop delay in it: the LQR
// on the predicted state, the delay as p steps of buffered input. Its
// discrete eigenvalues z (n + 4p of them; the delay buffer's sit at 0).
Eigen::VectorXcd DesignClosedLoopPoles(const InnerLoopModel& m);

// Compiles; throws std::invalid_argument naming the bad field.
InnerLoopModel CompileInnerLoop(const InnerLoopConfig& c, const RotorSetModel& rotors, double controller_dt_s,
                                double loop_delay_s, const NoiseLevels& noise);

// The largest |e_j| of each of the 16 error components e = x_t - x_m over
// `duration_s` of a hover without failure, sensor noise (the white part of
// `noise`) on the measured design states, the baseline K_x in the loop
// behind `delay_s`: the design model (3.2) with its integrators (3.7), exact
// zero-order hold at dT, a fixed random stream. The reference model sits at
// the hover equilibrium, so e is the measured state's wander about it.
Eigen::VectorXd MeasureHoverErrorNoise(const HoverModel& h, const Eigen::MatrixXd& K_x, double dT, double delay_s,
                                       const NoiseLevels& noise, double duration_s);

// The (3.23) gains: |diag(vartheta)| / (tau_min p r_max) + Gamma_0, with
// vartheta the row sums of theta_bar* (3.24) for Lambda = lambda_bar I, over
// the regressor [x_t - x_eq(r), 1].
Eigen::VectorXd Gains323(const control::AdaptiveModel& m, double lambda_bar, double r_max, double gamma0);

struct InnerLoopState {
  control::AdaptiveState law;
  Eigen::VectorXd x;                                   // 16, last extended state, measured
  Eigen::VectorXd z;                                   // n, the measured x with the motors' modelled state (n_w = 4)
  Eigen::VectorXd x_law;                               // n, the state the baseline gain acted on (the prediction)
  Eigen::Vector4d w_hat = Eigen::Vector4d::Zero();     // the motors' modelled input (n_w = 4)
  Eigen::MatrixXd u_buf;                               // 4 x (p+1), inputs issued, as the motors will make them
  long k = 0;                                          // control steps taken
  Eigen::Vector2d int_xy_W = Eigen::Vector2d::Zero();  // horizontal error integrals, world frame [m s]
  Eigen::Vector4d u = Eigen::Vector4d::Zero();         // last output (dU1, U2, U3, U4)
  Eigen::Vector3d trim_rpy = Eigen::Vector3d::Zero();  // calibrated hover attitude
  Eigen::Vector3d trim_sum = Eigen::Vector3d::Zero();
  long trim_samples = 0;
  bool calibrated = false;
  int paused = 0;               // controller steps of paused adaptation left
  long paused_steps = 0;        // steps the adaptation was paused, over the run
  Eigen::MatrixXd theta_saved;  // estimates before this step's update (pause)
  Eigen::VectorXd Lambda_saved;
  // The fault-tolerant loop once it has taken over (null before).
  std::shared_ptr<const FtcModel> ftc_model;
  FtcState ftc;
  FtcDetector ftc_detect;  // its detection of a lost rotor (takeover: estimate)
};

// State in trim at rest with y0 = (horizontal error to the command in the
// heading frame x, y [m], altitude z [m], heading psi [rad]).
InnerLoopState MakeInnerLoopState(const InnerLoopModel& m, const Eigen::Vector4d& y0);

// One control step: measurement, command (x, y, z [m], psi [rad]), the
// command's horizontal velocity (world frame [m/s]; zero for a fixed point)
// and acceleration (world frame [m/s^2]; read only with
// acceleration_feed_forward) in, U = (U1 [N], U2 [N], U3 [N], U4 [N m]) out.
Vec4 UpdateInnerLoop(const InnerLoopModel& m, InnerLoopState& s, const Measurement& meas,
                     const Eigen::Vector4d& command, const Eigen::Vector2d& command_velocity_W, double t_s,
                     const Eigen::Vector2d& command_acceleration_W = Eigen::Vector2d::Zero());

// The fault-tolerant loop takes over (m.config.ftc.enabled, not yet
// engaged) when the rotors' effectiveness `lambda` leaves one unable to hold
// the heading (LostRotors). Returns "" when it does not apply, else the
// event's text: the relaxed hover it flies, or why it cannot (then the law
// flies on).
// The loop is `ftc` with `takeover: estimate`: UpdateInnerLoop runs its
// detector (FtcDetector) until it takes over, and the caller engages it
// (EngageFtc) at the sample where ftc_detect.rotor is first set.
bool DetectsLoss(const InnerLoopModel& m);

std::string EngageFtc(const InnerLoopModel& m, InnerLoopState& s, const Vec4& lambda, const AeroCoefficients* aero,
                      double t_s);

// Collective health Lambda_11 as the law sees it: Lambda_hat for the
// CMRAC family, and for MRAC the implied estimate 1 / (1 + c), c the least-
// squares ratio of theta_hat's collective column to its ideal direction
// [K_1 on z, vz, int e_z; m g on the bias entry] (inner_loop.cpp).
double CollectiveHealthEstimate(const InnerLoopModel& m, const InnerLoopState& s);

}  // namespace raven::vehicles
