// The circle mission of thesis section 6.2.2: N vehicles circle the origin at
// radius r and height h, heading psi = 0, angular rate omega, equally spaced.
//
//   waypoint_i = (r cos th_i,cmd, r sin th_i,cmd, h, 0)                  (6.8)
//   th_i,des(eta) = omega eta + th_i,0,  th_i,0 = 2 pi i / N             (6.9)
//   e_i,form = wrap(th_i - th_i+1 + 2 pi / N), ring                      (6.10)
//   e_i,track = wrap(th_i - th_i,cmd)                                     (6.11)
//   th_i,cmd = f + th_i,des(eta),  eta_dot = 1 - g(e_track)              (6.12)
//   f = th_bias saturated at th_max                                       (6.13)
//   th_bias = argmin_th max_i |d_i - th|  (min-max, see README)           (6.14)
//   g = 0.5 [tanh(2 alpha (sum_i Q_i e_i,track^2 - beta)) + 1]            (6.15)
//
// Vehicles are indexed from 0 here, so vehicle 0 sits at phase 0. The
// measured phase of a vehicle is atan2(y, x) of its position. All angles are
// wrapped to (-pi, pi]. Baseline outer loop (adaptive = false): f = 0, g = 0.
#pragma once

#include <limits>
#include <vector>

#include <Eigen/Core>

#include "formation/waypoint_law.h"

namespace raven::formation {

// Wraps an angle to (-pi, pi].
double Wrap(double angle_rad);

// Measured phase of a position: atan2(y, x) [rad].
double Phase(const Eigen::Vector3d& p_W);

// Phase formation errors (6.10), wrapped: e_i = wrap(th_i - th_i+1 + 2 pi / N),
// vehicle N-1 paired with vehicle 0. theta: measured phases [rad], size N >= 2.
Eigen::VectorXd PhaseFormationErrors(const Eigen::VectorXd& theta_rad);

// Min-max centre on the circle of the angles a (6.14): the c minimising
// max_i |wrap(a_i - c)|, found in the chart centred on `chart_rad` (the
// previous bias), so that angles straddling +-pi are handled: the result is
// chart + midpoint of wrap(a_i - chart), wrapped. Exact when the angles span
// less than pi around the chart; for wider spreads it is the min-max centre
// of that chart.
double PhaseBias(const Eigen::VectorXd& a_rad, double chart_rad = 0.0);

// Constant parameters of the circle mission.
struct CircleConfig {
  int N = 4;                    // vehicles [-]
  double radius_m = 1.5;        // circle radius r [m] (6.8)
  double height_m = 1.0;        // height h [m] (6.8)
  double omega_radps = 0.5;     // angular rate [rad/s] (6.9), > 0 counter-clockwise
  bool adaptive = true;         // false: baseline outer loop, f = 0 and g = 0
  double alpha = 50.0;          // sigmoid slope at g = 0.5 [1/rad^2] (6.15)
  double beta = 0.04;           // cost sum Q_i e_i^2 at which g = 0.5 [rad^2] (6.15)
  double theta_max_rad = M_PI;  // bound on |f| [rad] (6.13); pi as in the thesis
  // Bound on how fast the bias f moves [rad/s]; infinity: (6.13)-(6.14) as
  // written, f jumps with its min-max centre. That centre is discontinuous:
  // when one vehicle's offset from its slot crosses +-pi (a failed vehicle
  // left behind by half a lap, or one flying through the circle's centre,
  // where its phase is undefined), the min and max trade places and f jumps
  // by up to pi, moving every other vehicle's command that far in one step.
  double bias_rate_radps = std::numeric_limits<double>::infinity();
  Eigen::VectorXd Q;  // per-vehicle weights, size N, or empty = all 1 (6.15)
  // kSlotOffsets (default): min-max over each vehicle's phase offset from its
  // unbiased slot; kFormationErrors: over the e_i,form of (6.10) literally.
  BiasSource bias_source = BiasSource::kSlotOffsets;
  // The bias's own rate of change in the slots' feed-forward velocity (and
  // centripetal acceleration): a command moved by f moves at r df/dt, so the
  // velocity fed forward is the command's own. false: the unbiased slot's,
  // and a vehicle follows the bias's motion from its errors alone. f's rate
  // steps the fed velocity by up to r bias_rate_radps beyond the slot's own
  // steps; the inner loops' gain rule designs for both
  // (worlds::CommandVelocityStep).
  bool bias_velocity = true;
  // false: the vehicle furthest from the others (its offset from its slot
  // the furthest from their median, among the vehicles the law flies) keeps
  // its unbiased slot, and only the others' commands move by f toward it, so
  // that its own error, which its inner loop (and an adaptive one's
  // estimates) acts on, is not halved: section 6.4's "forces the other
  // vehicles to take evasive action". true: f moves every command, the
  // failed vehicle's too ((6.12) read literally).
  bool bias_self = false;

  // Throws std::invalid_argument naming the first bad field.
  void validate() const;
};

// What a mission manager (formation/mission.h) may change from one step to
// the next. Step without it (nullptr) flies (6.8)-(6.15) exactly as written;
// a default-constructed CircleSlots flies them bit for bit the same.
struct CircleSlots {
  // th_i,0 of (6.9), size N; empty: 2 pi i / N. The ring's formation errors
  // (6.10) then compare each pair's phase difference with its slots' own.
  Eigen::VectorXd phase_rad;
  // Each slot's radius [m], size N; empty: radius_m for every slot.
  Eigen::VectorXd radius_m;
  // How fast each slot's phase [rad/s] and radius [m/s] are being moved,
  // size N or empty (= 0): added to the waypoint's feed-forward velocity, so
  // that a vehicle following a moving slot is not left behind it.
  Eigen::VectorXd phase_rate_radps, radius_rate_mps;
  // The vehicles the law flies, size N (non-zero: flown); empty: all. An
  // inactive vehicle's phase is in neither the bias (6.14) nor the cost
  // (6.15), and the ring of (6.10) closes over it (its e_form is 0). Its
  // waypoint is still its slot's; the caller may fly it elsewhere.
  std::vector<char> active;
  // The mission's time scale: eta_dot = rate (1 - g) (adaptive), eta_dot =
  // rate (baseline); the feed-forward velocity scales with it. In [0, 1].
  double rate = 1.0;

  // Throws std::invalid_argument naming the first bad field (sizes against
  // N, finite phases and rates, radii > 0, at least one active vehicle,
  // rate in [0, 1]).
  void validate(int N) const;
};

// Mutable state of the circle mission's outer loop.
struct CircleState {
  double eta = 0.0;         // temporal coordinate [s] (6.12)
  double theta_bias = 0.0;  // last saturated bias f [rad]: chart for the next min-max (6.13)
  double lag_s = 0.0;       // baseline only: how far eta has fallen behind t under rate < 1 [s]
};

// Initial state: eta = eta0_s (the mission's start time), no bias.
CircleState MakeCircleState(const CircleConfig& cfg, double eta0_s = 0.0);

// Commanded waypoint of one vehicle (6.8), world frame.
struct Waypoint {
  double x_m = 0.0, y_m = 0.0, z_m = 0.0;  // position [m]
  double psi_rad = 0.0;                    // heading [rad]
  double vx_mps = 0.0, vy_mps = 0.0;       // feed-forward velocity of the slot, omega (1 - g) r [m/s]
  // The slot's centripetal acceleration, -r (omega (1 - g))^2 toward the
  // centre [m/s^2]. Its tangential acceleration (where g switches, or the
  // start's ramp) is left out: g's sigmoid makes it a step.
  double ax_mps2 = 0.0, ay_mps2 = 0.0;
};

// One evaluation of the outer loop.
struct CircleOutput {
  Eigen::VectorXd theta_cmd;        // commanded phases th_i,cmd, wrapped [rad], size N (6.12)
  std::vector<Waypoint> waypoints;  // size N (6.8)
  Eigen::VectorXd theta;            // measured phases [rad], size N
  Eigen::VectorXd e_form;           // phase formation errors [rad], size N (6.10)
  Eigen::VectorXd e_track;          // tracking errors [rad], size N (6.11)
  double theta_bias = 0.0;          // saturated bias f [rad] (6.13)
  double theta_bias_raw = 0.0;      // bias before saturation [rad] (6.14)
  double cost = 0.0;                // sum_i Q_i e_i,track^2 [rad^2]
  double g = 0.0;                   // velocity shaping (6.15)
  double eta = 0.0;                 // eta used for these waypoints (before the advance) [s]
};

// The waypoint (6.8) of vehicle i at the commanded phase theta_cmd, with the
// slot's feed-forward velocity: rate omega (1 - g) tangent to the circle,
// plus the slot's own motion when the slots give it.
// bias_rate_radps: how fast f moved over the last step, added to the phase
// rate (CircleConfig::bias_velocity).
Waypoint SlotWaypoint(const CircleConfig& cfg, const CircleSlots& slots, int i, double theta_cmd_rad, double g,
                      double bias_rate_radps = 0.0);

// Evaluates the outer loop for measured positions (size N, world frame, m) and
// advances the state by dt_s. Adaptive: eta from the state, advanced by
// (1 - g) dt. Baseline: eta = t_s (so the waypoints are exactly
// th_i,des(t), eq. 6.9 with f = g = 0), and the state's eta becomes t_s + dt_s.
// With slots (a mission manager's changes, above): eta advanced by
// rate (1 - g) dt; baseline eta = t_s - lag_s, and lag_s grows by
// (1 - rate) dt.
CircleOutput Step(const CircleConfig& cfg, CircleState& state, const std::vector<Eigen::Vector3d>& positions_W,
                  double t_s, double dt_s, const CircleSlots* slots = nullptr);

}  // namespace raven::formation
