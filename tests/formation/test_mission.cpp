// The health-aware mission manager (formation/mission.h): each policy's
// geometry (slots, landing point, re-spacing), its timing, and its errors.
#include "formation/mission.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

namespace raven::formation {
namespace {

constexpr double kPi = M_PI;
constexpr double kDt = 0.01;

struct Flight {
  MissionConfig cfg;
  CircleConfig circle;
  MissionState s;
  std::vector<char> degraded;
  Eigen::VectorXd err;
  std::vector<Eigen::Vector3d> cmd;
  std::vector<Eigen::Vector2d> vel;  // the commands' horizontal velocity (empty: at rest)
  Flight(MissionPolicy p, int N = 4) {
    cfg.policy = p;
    circle.N = N;
    s = MakeMissionState(cfg, circle);
    degraded.assign(N, 0);
    err = Eigen::VectorXd::Zero(N);
    for (int i = 0; i < N; ++i)
      cmd.emplace_back(circle.radius_m * std::cos(2 * kPi * i / N), circle.radius_m * std::sin(2 * kPi * i / N),
                       circle.height_m);
  }
  MissionOutput at(double t) { return UpdateMission(cfg, circle, s, t, degraded, err, cmd, vel); }
};

// The gap from vehicle i's slot to vehicle j's, counter-clockwise, in (0, 2 pi).
double Gap(const Eigen::VectorXd& p, int i, int j) {
  const double g = std::fmod(p[j] - p[i], 2 * kPi);
  return g < 0 ? g + 2 * kPi : g;
}

TEST(MissionPolicyNames, RoundTrip) {
  for (const char* n : {"none", "widen", "retire", "slow"}) {
    const auto p = ParseMissionPolicy(n);
    ASSERT_TRUE(p.has_value()) << n;
    EXPECT_STREQ(MissionPolicyName(*p), n);
  }
  EXPECT_FALSE(ParseMissionPolicy("Widen").has_value());
  EXPECT_FALSE(ParseMissionPolicy("").has_value());
}

TEST(Mission, NoneChangesNothingWhateverTheDecisions) {
  Flight f(MissionPolicy::kNone);
  f.degraded[1] = 1;
  f.err[1] = 2.0;
  const MissionOutput o = f.at(5.0);
  EXPECT_TRUE(o.actions.empty());
  EXPECT_EQ(o.slots.phase_rad.size(), 0);
  EXPECT_TRUE(o.slots.active.empty());
  EXPECT_EQ(o.slots.rate, 1.0);
  for (const auto& w : o.override_wp) EXPECT_FALSE(w.has_value());
}

TEST(Mission, APolicyWithoutADecisionFliesTheLawAsWritten) {
  for (MissionPolicy p : {MissionPolicy::kWiden, MissionPolicy::kRetire, MissionPolicy::kSlow}) {
    Flight f(p);
    for (int k = 0; k < 500; ++k) {
      f.err[2] = 0.5 * std::sin(0.1 * k);  // tracking errors alone decide nothing here
      const MissionOutput o = f.at(k * kDt);
      ASSERT_TRUE(o.actions.empty());
      ASSERT_EQ(o.slots.phase_rad.size(), 0);
      ASSERT_EQ(o.slots.radius_m.size(), 0);
      ASSERT_TRUE(o.slots.active.empty());
      ASSERT_EQ(o.slots.rate, 1.0);
    }
  }
}

TEST(Mission, WidenGivesTheDegradedVehicleWiderGapsAndKeepsItsSlot) {
  Flight f(MissionPolicy::kWiden);
  f.cfg.widen_radius_m = 0.4;
  f.at(0.0);
  f.degraded[1] = 1;
  const MissionOutput o0 = f.at(10.0);
  ASSERT_EQ(o0.actions.size(), 1u);
  EXPECT_EQ(o0.actions[0].what, "widen");
  EXPECT_EQ(o0.actions[0].vehicle, 1);
  // At the decision the slots have not moved yet: no step in any command.
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(Wrap(o0.slots.phase_rad[i] - 2 * kPi * i / 4), 0.0, 1e-12) << i;
  MissionOutput o;
  for (double t = 10.0; t <= 10.0 + f.cfg.respace_s + 1e-9; t += kDt) o = f.at(t);
  const Eigen::VectorXd& p = o.slots.phase_rad;
  EXPECT_NEAR(Wrap(p[1] - kPi / 2), 0.0, 1e-12);  // its own slot kept
  const double healthy = Gap(p, 2, 3);
  EXPECT_NEAR(Gap(p, 3, 0), healthy, 1e-9);
  EXPECT_NEAR(Gap(p, 0, 1), f.cfg.widen_gap * healthy, 1e-9);
  EXPECT_NEAR(Gap(p, 1, 2), f.cfg.widen_gap * healthy, 1e-9);
  EXPECT_NEAR(Gap(p, 0, 1) + Gap(p, 1, 2) + Gap(p, 2, 3) + Gap(p, 3, 0), 2 * kPi, 1e-9);
  EXPECT_NEAR(o.slots.radius_m[1], f.circle.radius_m + 0.4, 1e-12);
  EXPECT_NEAR(o.slots.radius_m[0], f.circle.radius_m, 1e-12);
  // Healthy again: back to the equal slots, over the same time.
  f.degraded[1] = 0;
  const MissionOutput back = f.at(20.0);
  ASSERT_EQ(back.actions.size(), 1u);
  EXPECT_EQ(back.actions[0].what, "equal");
  for (double t = 20.0; t <= 20.0 + f.cfg.respace_s + 1e-9; t += kDt) o = f.at(t);
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(Wrap(o.slots.phase_rad[i] - 2 * kPi * i / 4), 0.0, 1e-9) << i;
    EXPECT_NEAR(o.slots.radius_m[i], f.circle.radius_m, 1e-12) << i;
  }
}

TEST(Mission, SlotsMoveSmoothlyWithNoStepInTheirRate) {
  Flight f(MissionPolicy::kWiden);
  f.cfg.widen_gap = 2.0;
  f.at(0.0);
  f.degraded[0] = 1;
  Eigen::VectorXd prev = f.at(1.0).slots.phase_rad, prev_rate = Eigen::VectorXd::Zero(4);
  double max_jump = 0.0, max_rate_change = 0.0;
  for (double t = 1.0 + kDt; t < 1.0 + f.cfg.respace_s + 1.0; t += kDt) {
    const Eigen::VectorXd p = f.at(t).slots.phase_rad;
    const Eigen::VectorXd rate = (p - prev) / kDt;
    max_jump = std::max(max_jump, (p - prev).cwiseAbs().maxCoeff());
    max_rate_change = std::max(max_rate_change, (rate - prev_rate).cwiseAbs().maxCoeff());
    prev = p;
    prev_rate = rate;
  }
  // Vehicles 1 and 3 move farthest, pi/6 each (from pi/2 to 2 pi/3, from
  // 3 pi/2 to 4 pi/3); a smoothstep over respace_s moves a slot at most 1.5x
  // its mean rate, and its rate changes by O(dt) from step to step.
  EXPECT_GT(max_jump, 1.5 * (kPi / 6) / f.cfg.respace_s * kDt * 0.99);
  EXPECT_LT(max_jump, 1.5 * (kPi / 6) / f.cfg.respace_s * kDt * 1.01);
  EXPECT_LT(max_rate_change, 0.01);
}

// The policies' decisions and geometry with the manager's speed changes
// as steps (ramp 0); the ramps are checked on their own below.
TEST(Mission, RetireSendsTheVehicleOutInItsGapThenDownAndReSpacesTheOthers) {
  Flight f(MissionPolicy::kRetire);
  f.cfg.ramp_s = 0.0;
  f.cfg.respace_s = 2.0;  // the others are on their new slots before it is out
  f.at(0.0);
  f.degraded[1] = 1;  // vehicle 1 at phase pi/2
  const MissionOutput o0 = f.at(10.0);
  ASSERT_EQ(o0.actions.size(), 1u);
  EXPECT_EQ(o0.actions[0].what, "retire");
  ASSERT_EQ(o0.slots.active.size(), 4u);
  EXPECT_EQ(o0.slots.active[1], 0);
  EXPECT_EQ(o0.slots.active[0] + o0.slots.active[2] + o0.slots.active[3], 3);
  // On the way out the circle flies it, in its slot, at a growing radius.
  const double out_s = f.cfg.land_offset_m / f.cfg.land_speed_mps;
  MissionOutput mid = f.at(10.0 + 0.5 * out_s);
  EXPECT_FALSE(mid.override_wp[1].has_value());
  EXPECT_NEAR(mid.slots.radius_m[1], f.circle.radius_m + 0.5 * f.cfg.land_offset_m, 1e-9);
  EXPECT_NEAR(mid.slots.radius_m[0], f.circle.radius_m, 1e-12);
  // Its slot stays in the middle of the widest gap: the others re-space to
  // three equal slots, the farthest moved least (pi/6 each for vehicles 0
  // and 2, vehicle 3 opposite the gap not at all).
  const MissionOutput o = f.at(10.0 + f.cfg.respace_s);
  const Eigen::VectorXd& p = o.slots.phase_rad;
  EXPECT_NEAR(Gap(p, 2, 3), 2 * kPi / 3, 1e-9);
  EXPECT_NEAR(Gap(p, 3, 0), 2 * kPi / 3, 1e-9);
  EXPECT_NEAR(Gap(p, 0, 2), 2 * kPi / 3, 1e-9);
  EXPECT_NEAR(Wrap(p[3] - 3 * kPi / 2), 0.0, 1e-9);
  EXPECT_NEAR(std::abs(Wrap(p[0] - 0.0)), kPi / 6, 1e-9);
  EXPECT_NEAR(std::abs(Wrap(p[2] - kPi)), kPi / 6, 1e-9);
  EXPECT_NEAR(Gap(p, 0, 1), kPi / 3, 1e-9);  // 60 degrees to either neighbour
  EXPECT_NEAR(Gap(p, 1, 2), kPi / 3, 1e-9);
  // Out beyond the circle: it stops where its last command was and goes
  // straight down.
  f.cmd[1] = Eigen::Vector3d(-0.4, 2.47, 1.0);  // the circle's last waypoint for it
  MissionOutput land;
  double t = 10.0 + f.cfg.respace_s;
  while (!land.override_wp.size() || !land.override_wp[1]) land = f.at(t += kDt);
  EXPECT_NEAR(t, 10.0 + out_s, kDt + 1e-9);
  ASSERT_EQ(land.actions.size(), 1u);
  EXPECT_EQ(land.actions[0].what, "land");
  const auto wp = [&](double tt) { return *f.at(tt).override_wp[1]; };
  const Waypoint half = wp(t + 0.5 * (1.0 - f.cfg.land_height_m) / f.cfg.land_speed_mps);
  EXPECT_NEAR(half.x_m, -0.4, 1e-12);
  EXPECT_NEAR(half.y_m, 2.47, 1e-12);
  EXPECT_NEAR(half.z_m, 0.5 * (1.0 + f.cfg.land_height_m), 1e-9);
  const Waypoint landed = wp(t + 10.0);
  EXPECT_NEAR(landed.z_m, f.cfg.land_height_m, 1e-12);
  EXPECT_EQ(landed.vx_mps, 0.0);
  EXPECT_EQ(landed.vy_mps, 0.0);
  // Healthy again, a retired vehicle stays retired.
  f.degraded[1] = 0;
  const MissionOutput later = f.at(t + 20.0);
  EXPECT_TRUE(later.actions.empty());
  EXPECT_EQ(later.slots.active[1], 0);
}

TEST(Mission, TheLastVehicleOfTheFormationIsNotRetired) {
  Flight f(MissionPolicy::kRetire, 2);
  f.at(0.0);
  f.degraded = {1, 1};
  const MissionOutput o = f.at(1.0);
  ASSERT_EQ(o.actions.size(), 2u);
  EXPECT_EQ(o.actions[0].what, "retire");
  EXPECT_EQ(o.actions[1].what, "keep");
  EXPECT_EQ(o.slots.active[1], 1);
}

TEST(Mission, SlowWaitsUntilTheDegradedVehicleTracksForTheDwell) {
  Flight f(MissionPolicy::kSlow);
  f.cfg.ramp_s = 0.0;
  f.at(0.0);
  f.degraded[2] = 1;
  f.err[2] = 0.6;
  const MissionOutput o = f.at(5.0);
  ASSERT_EQ(o.actions.size(), 1u);
  EXPECT_EQ(o.actions[0].what, "slow");
  EXPECT_EQ(o.slots.rate, f.cfg.slow_rate);
  // Back within track_ok from 8 s, but off again at 8.5 s: the dwell restarts.
  double resumed = NAN;
  for (double t = 5.0 + kDt; t < 15.0 && std::isnan(resumed); t += kDt) {
    f.err[2] = t < 8.0 ? 0.6 : (t > 8.495 && t < 8.605) ? 0.3 : 0.05;
    const MissionOutput m = f.at(t);
    if (!m.actions.empty()) {
      EXPECT_EQ(m.actions[0].what, "resume");
      EXPECT_EQ(m.slots.rate, 1.0);
      resumed = t;
    } else {
      EXPECT_EQ(m.slots.rate, f.cfg.slow_rate) << t;
    }
  }
  EXPECT_NEAR(resumed, 8.61 + f.cfg.resume_dwell_s, 1e-6);
  // Still degraded but tracking: no second slowing for the same decision.
  f.err[2] = 0.6;
  EXPECT_EQ(f.at(20.0).slots.rate, 1.0);
}

// Slow and resume change the formation's speed by a smoothstep over ramp_s:
// no step larger than the smoothstep's peak slope allows, the slow speed
// reached ramp_s after the decision, and full speed ramp_s after resume.
TEST(Mission, SlowAndResumeRampTheFormationsSpeed) {
  Flight f(MissionPolicy::kSlow);
  ASSERT_GT(f.cfg.ramp_s, 0.0);
  const double T = f.cfg.ramp_s, drop = 1.0 - f.cfg.slow_rate;
  const double max_step = 1.5 * drop / T * kDt * 1.001;
  f.at(0.0);
  f.degraded[2] = 1;
  f.err[2] = 0.6;
  double last = f.at(5.0).slots.rate, resumed = NAN, biggest = 0.0;
  EXPECT_LT(1.0 - last, max_step);
  for (double t = 5.0 + kDt; t < 30.0; t += kDt) {
    f.err[2] = t < 9.0 ? 0.6 : 0.05;
    const MissionOutput m = f.at(t);
    if (!m.actions.empty() && m.actions[0].what == "resume") resumed = t;
    biggest = std::max(biggest, std::abs(m.slots.rate - last));
    last = m.slots.rate;
    if (t > 5.0 + T + 1e-9 && t < 9.0) {
      EXPECT_EQ(m.slots.rate, f.cfg.slow_rate) << t;
    }
    if (!std::isnan(resumed) && t > resumed + T + 1e-9) {
      EXPECT_EQ(m.slots.rate, 1.0) << t;
    }
  }
  EXPECT_FALSE(std::isnan(resumed));
  EXPECT_LE(biggest, max_step);
  EXPECT_GT(biggest, 0.5 * max_step);
}

// A retiring vehicle's way out, its stop above the landing point and its
// descent, each ramped: its outward speed rises to land_speed by a
// smoothstep; its command's horizontal velocity falls from where it was to
// rest over ramp_s, coming to rest at the announced landing point,
// land_offset outside the circle; it goes down rest to rest, never faster
// than land_speed.
TEST(Mission, RetireRampsTheWayOutTheStopAndTheDescent) {
  Flight f(MissionPolicy::kRetire);
  const double T = f.cfg.ramp_s, v = f.cfg.land_speed_mps;
  f.at(0.0);
  f.degraded[1] = 1;  // vehicle 1 at phase pi/2: its slot on +y
  f.vel.assign(4, Eigen::Vector2d::Zero());
  f.at(10.0);
  double last_rate = 0.0, last_radius = f.circle.radius_m, biggest = 0.0;
  MissionOutput o;
  double t = 10.0;
  for (;;) {
    o = f.at(t += kDt);
    if (o.override_wp[1]) break;
    const double rate = o.slots.radius_rate_mps[1];
    biggest = std::max(biggest, std::abs(rate - last_rate));
    EXPECT_NEAR((o.slots.radius_m[1] - last_radius) / kDt, 0.5 * (rate + last_rate), 0.01 * v) << t;
    last_rate = rate;
    last_radius = o.slots.radius_m[1];
    // As the circle flies its slot (radially out; the slot's turning left out).
    f.cmd[1] = Eigen::Vector3d(0.0, o.slots.radius_m[1], f.circle.height_m);
    f.vel[1] = Eigen::Vector2d(0.0, rate);
    ASSERT_LT(t, 100.0);
  }
  EXPECT_LE(biggest, 1.5 * v / T * kDt * 1.001);
  EXPECT_NEAR(last_rate, v, 1e-12);
  ASSERT_EQ(o.actions.size(), 1u);
  EXPECT_EQ(o.actions[0].what, "land");
  const Eigen::Vector2d v0 = f.vel[1];
  const Eigen::Vector2d rest = f.cmd[1].head<2>() + 0.5 * T * v0;
  EXPECT_NEAR(rest.norm(), f.circle.radius_m + f.cfg.land_offset_m, v * kDt);
  char where[64];
  std::snprintf(where, sizeof where, "(%.2f, %.2f)", rest.x(), rest.y());
  EXPECT_NE(o.actions[0].detail.find(where), std::string::npos) << o.actions[0].detail;
  const Waypoint first = *o.override_wp[1];
  EXPECT_NEAR(first.vy_mps, v0.y(), 1e-12);
  Waypoint prev = first;
  double max_dv = 0.0, max_vz = 0.0;
  for (double tt = t + kDt; tt < t + 30.0; tt += kDt) {
    const Waypoint w = *f.at(tt).override_wp[1];
    // The command's position moves at the velocity it carries.
    EXPECT_NEAR((w.y_m - prev.y_m) / kDt, 0.5 * (w.vy_mps + prev.vy_mps), 1e-3) << tt;
    max_dv = std::max(max_dv, std::hypot(w.vx_mps - prev.vx_mps, w.vy_mps - prev.vy_mps));
    max_vz = std::max(max_vz, (prev.z_m - w.z_m) / kDt);
    EXPECT_LE(w.z_m, prev.z_m + 1e-12) << tt;
    prev = w;
  }
  EXPECT_LE(max_dv, 1.5 * v0.norm() / T * kDt * 1.001);
  EXPECT_LE(max_vz, v * (1.0 + 1e-9));
  EXPECT_NEAR(prev.x_m, rest.x(), 1e-12);
  EXPECT_NEAR(prev.y_m, rest.y(), 1e-12);
  EXPECT_EQ(prev.z_m, f.cfg.land_height_m);
  EXPECT_EQ(prev.vx_mps, 0.0);
  EXPECT_EQ(prev.vy_mps, 0.0);
}

TEST(Mission, WidenedSlotsAreAFormationForTheCircleLaw) {
  Flight f(MissionPolicy::kWiden);
  f.circle.adaptive = true;
  f.at(0.0);
  f.degraded[3] = 1;
  MissionOutput o;
  for (double t = 1.0; t < 6.0; t += kDt) o = f.at(t);
  CircleState cs = MakeCircleState(f.circle, 2.0);
  std::vector<Eigen::Vector3d> pos;
  for (int i = 0; i < 4; ++i) {
    const double a = f.circle.omega_radps * 2.0 + o.slots.phase_rad[i];
    pos.emplace_back(o.slots.radius_m[i] * std::cos(a), o.slots.radius_m[i] * std::sin(a), 1.0);
  }
  const CircleOutput c = Step(f.circle, cs, pos, 2.0, kDt, &o.slots);
  EXPECT_NEAR(c.e_form.norm(), 0.0, 1e-9);
  EXPECT_NEAR(c.e_track.norm(), 0.0, 1e-9);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(c.waypoints[i].x_m, pos[i].x(), 1e-9);
}

TEST(Mission, BadConfigurationsNameTheirField) {
  auto expect_field = [](MissionConfig c, const std::string& field) {
    try {
      c.validate();
      ADD_FAILURE() << "no error for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).rfind(field + ":", 0), 0u) << e.what();
    }
  };
  EXPECT_NO_THROW(MissionConfig{}.validate());
  MissionConfig c;
  c.widen_gap = 1.0;
  expect_field(c, "widen_gap");
  c = {};
  c.widen_radius_m = -0.1;
  expect_field(c, "widen_radius_m");
  c = {};
  c.respace_s = 0.0;
  expect_field(c, "respace_s");
  c = {};
  c.slow_rate = 1.0;
  expect_field(c, "slow_rate");
  c = {};
  c.track_ok_m = NAN;
  expect_field(c, "track_ok_m");
  c = {};
  c.resume_dwell_s = -1.0;
  expect_field(c, "resume_dwell_s");
  c = {};
  c.land_offset_m = 0.0;
  expect_field(c, "land_offset_m");
  c = {};
  c.land_speed_mps = INFINITY;
  expect_field(c, "land_speed_mps");
  c = {};
  c.land_height_m = NAN;
  expect_field(c, "land_height_m");
  Flight f(MissionPolicy::kWiden);
  EXPECT_THROW(UpdateMission(f.cfg, f.circle, f.s, 0.0, {0, 0}, f.err, f.cmd), std::invalid_argument);
}

}  // namespace
}  // namespace raven::formation
