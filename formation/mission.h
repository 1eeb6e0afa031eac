// The health-aware mission manager (thesis section 7.2: the
// health estimate "passed to the mission manager, allowing it to decide
// which vehicles can perform certain tasks or which vehicles need to come in
// for repairs"). It reads each vehicle's health decision (formation/health.h)
// and tracking error, and changes the circle mission (formation/circle.h)
// through CircleSlots, by the policy the scenario chooses:
//
//   none    the mission as written (today's behaviour).
//   widen   the gaps on either side of a degraded vehicle grow to
//           widen_gap times a healthy pair's gap; the degraded vehicle (the
//           first by index, if several) keeps its slot's phase (it is the one
//           least able to manoeuvre) and the others re-space around it; its slot's radius grows by
//           widen_radius_m (clearance from the pillar at the centre). When it
//           is healthy again the equal slots return.
//   retire  the degraded vehicle leaves the circle: the law stops flying it
//           (CircleSlots::active) and the others re-space to N - 1 equal
//           slots, each moved as little as possible (the min-max shift),
//           which leaves its slot in the middle of the widest gap. It flies
//           on with that slot, in the gap, while the slot's radius grows at
//           land_speed_mps to land_offset_m outside the circle (so the
//           others never sweep through where it is); there its command stops
//           and goes straight down to land_height_m at land_speed_mps. The
//           landing point is land_offset_m outside the circle, clear of every
//           slot on it. A retired vehicle does not come back.
//   slow    the whole formation runs at slow_rate of its speed from the
//           degraded decision until the degraded vehicle has been within
//           track_ok_m of its command for resume_dwell_s; then full speed.
//
// Slot changes are never steps: each slot moves from where it was to where
// it is going over respace_s, on a smoothstep (zero rate at both ends).
// Everything is a pure function of the state the caller owns.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "formation/circle.h"

namespace raven::formation {

enum class MissionPolicy { kNone, kWiden, kRetire, kSlow };

// "none", "widen", "retire", "slow"; nullopt for anything else.
std::optional<MissionPolicy> ParseMissionPolicy(const std::string& name);
const char* MissionPolicyName(MissionPolicy p);

struct MissionConfig {
  MissionPolicy policy = MissionPolicy::kNone;
  double widen_gap = 1.5;       // widen: a gap next to a degraded vehicle, in healthy gaps [-] (> 1)
  double widen_radius_m = 0.0;  // widen: how far the degraded vehicle's slot moves out [m] (>= 0)
  double respace_s = 4.0;       // widen, retire: how long a slot takes to move [s] (> 0)
  double slow_rate = 0.5;       // slow: the formation's speed while it waits [-] in (0, 1)
  double track_ok_m = 0.15;     // slow: within this of its command a vehicle tracks again [m] (> 0)
  double resume_dwell_s = 1.0;  // slow: for this long before full speed [s] (>= 0)
  double land_offset_m = 1.5;   // retire: the landing point's distance outside the circle [m] (> 0)
  double land_speed_mps = 0.3;  // retire: the speed of the retiring vehicle's command [m/s] (> 0)
  double land_height_m = 0.0;   // retire: the landing point's height (its command) [m]
  // Every speed change the manager makes (slow, resume, a retiring vehicle's
  // way out, its stop and its descent) is a smoothstep over ramp_s, not a
  // step [s] (>= 0; 0: a step). A smoothstep change dv over T asks for a
  // peak acceleration of 1.5 dv / T. 3 s, as the formation start's ramp: at
  // the flight test's omega 0.4 rad/s on 1.5 m, slow and resume (0.3 m/s)
  // and the way out (0.3 m/s) ask for 0.15 m/s^2; the largest change, a
  // retiring vehicle coming to rest 1.5 m outside the circle (omega 3 m tangential
  // and 0.3 m/s outward, 1.24 m/s), for 0.62 m/s^2, a tilt of
  // atan(0.62 / g) = 3.6 deg.
  double ramp_s = 3.0;

  // Throws std::invalid_argument naming the first bad field.
  void validate() const;
};

// One retiring (or retired) vehicle's way out.
struct Retirement {
  double t0_s = 0.0;                               // the decision [s]
  bool descending = false;                         // out beyond the circle: going down
  double descent_t0_s = NAN;                       // when it began to go down [s]
  Eigen::Vector3d from = Eigen::Vector3d::Zero();  // its command then [m]
  Eigen::Vector2d v0 = Eigen::Vector2d::Zero();    // its command's horizontal velocity then [m/s]
  // Where the command comes to rest, land_offset_m outside the circle:
  // `from` plus the stop's v0 ramp_s / 2, at land_height_m [m].
  Eigen::Vector3d landing = Eigen::Vector3d::Zero();
};

struct MissionState {
  int N = 0;
  std::vector<char> degraded;       // the last health decision seen, per vehicle
  std::vector<char> retired;        // per vehicle
  std::vector<Retirement> way_out;  // per vehicle (meaningful where retired)
  // The slots' transition: from (phase, radius) at t0 to the targets.
  Eigen::VectorXd phase_from, phase_to, radius_from, radius_to;
  double respace_t0_s = NAN;  // NaN: no transition has begun
  // slow: the vehicles the formation waits for, and since when each tracks.
  std::vector<char> waiting_for;
  std::vector<double> tracking_since_s;
  bool slowing = false;
  // The formation's speed: a smoothstep from rate_from to rate_to begun at
  // rate_t0_s (NaN: none yet, rate_to).
  double rate_from = 1.0, rate_to = 1.0, rate_t0_s = NAN;
};

MissionState MakeMissionState(const MissionConfig& cfg, const CircleConfig& circle);

// A decision of the manager, for the events and the video.
struct MissionAction {
  double t_s = 0.0;
  int vehicle = -1;    // the vehicle it is about (-1: the formation)
  std::string what;    // "widen", "equal", "retire", "land", "keep", "slow", "resume"
  std::string detail;  // one line for a reader
};

struct MissionOutput {
  CircleSlots slots;  // what the circle's Step flies now
  // Per vehicle: a command that replaces the circle's waypoint (a retired
  // vehicle's descent), else nullopt.
  std::vector<std::optional<Waypoint>> override_wp;
  std::vector<MissionAction> actions;  // decisions taken at this step
};

// One step of the manager at time t_s (non-decreasing), before the circle's
// Step: degraded (per vehicle, the health monitor's decision now),
// track_error_m (per vehicle, distance from its command [m]), commanded
// (per vehicle, its last command [m]: where a retired vehicle's stop
// starts) and commanded_velocity (per vehicle, that command's horizontal
// velocity [m/s], from which the stop ramps down; empty: at rest).
MissionOutput UpdateMission(const MissionConfig& cfg, const CircleConfig& circle, MissionState& s, double t_s,
                            const std::vector<char>& degraded, const Eigen::VectorXd& track_error_m,
                            const std::vector<Eigen::Vector3d>& commanded,
                            const std::vector<Eigen::Vector2d>& commanded_velocity = {});

// The slot phases the manager aims for (exposed for the tests): equal
// slots 2 pi i / N when nothing is degraded and nothing retired; widen:
// gaps next to a degraded vehicle widen_gap times a healthy gap, the first
// degraded vehicle's phase kept; retire: the active vehicles on equal slots
// 2 pi / N_active apart, shifted to move the farthest one least from
// `current` (its phases now).
Eigen::VectorXd TargetPhases(const MissionConfig& cfg, int N, const std::vector<char>& degraded,
                             const std::vector<char>& retired, const Eigen::VectorXd& current);

}  // namespace raven::formation
