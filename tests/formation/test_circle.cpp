// Circle mission (6.8)-(6.15).
#include "formation/circle.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace raven::formation {
namespace {

constexpr double kPi = M_PI;

Eigen::Vector3d OnCircle(const CircleConfig& c, double phase) {
  return {c.radius_m * std::cos(phase), c.radius_m * std::sin(phase), c.height_m};
}

// Vehicles on their unbiased slots at eta, each shifted by offsets[i] [rad].
std::vector<Eigen::Vector3d> Slots(const CircleConfig& c, double eta, const std::vector<double>& offsets = {}) {
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < c.N; ++i)
    p.push_back(OnCircle(c, c.omega_radps * eta + 2 * kPi * i / c.N + (offsets.empty() ? 0.0 : offsets[i])));
  return p;
}

TEST(CircleAngles, WrapIsIntoMinusPiPi) {
  EXPECT_DOUBLE_EQ(Wrap(kPi), kPi);
  EXPECT_DOUBLE_EQ(Wrap(-kPi), kPi);
  EXPECT_NEAR(Wrap(kPi + 0.1), -kPi + 0.1, 1e-12);
  EXPECT_NEAR(Wrap(-kPi - 0.1), kPi - 0.1, 1e-12);
  EXPECT_NEAR(Wrap(7 * kPi + 0.2), -kPi + 0.2, 1e-9);
  EXPECT_NEAR(Wrap(-0.3), -0.3, 1e-15);
  for (double a = -20.0; a < 20.0; a += 0.37) {
    const double w = Wrap(a);
    EXPECT_GT(w, -kPi);
    EXPECT_LE(w, kPi);
    EXPECT_NEAR(std::remainder(w - a, 2 * kPi), 0.0, 1e-9);
  }
}

TEST(CircleAngles, FormationErrorsWrapAcrossPi) {
  // Slots straddling the seam: phases pi - 0.05 and its neighbours.
  CircleConfig c;
  const double eta = (kPi - 0.05) / c.omega_radps;  // vehicle 0 at pi - 0.05
  std::vector<double> th;
  for (const auto& p : Slots(c, eta)) th.push_back(Phase(p));
  const Eigen::VectorXd e = PhaseFormationErrors(Eigen::Map<Eigen::VectorXd>(th.data(), th.size()));
  EXPECT_NEAR(e.norm(), 0.0, 1e-12);
  Eigen::VectorXd t2 = Eigen::Map<Eigen::VectorXd>(th.data(), th.size());
  t2[0] = Wrap(t2[0] + 0.1);  // vehicle 0 ahead by 0.1: crosses +pi to -pi + 0.05
  const Eigen::VectorXd e2 = PhaseFormationErrors(t2);
  EXPECT_NEAR(e2[0], 0.1, 1e-12);   // th_0 - th_1 + pi/2
  EXPECT_NEAR(e2[3], -0.1, 1e-12);  // th_3 - th_0 + pi/2
}

TEST(CircleAngles, PhaseBiasIsTheMinMaxCentreAcrossTheSeam) {
  Eigen::Vector2d a(kPi - 0.1, -kPi + 0.3);  // 0.4 rad apart across the seam
  const double c = PhaseBias(a, kPi - 0.2);
  EXPECT_NEAR(Wrap(c - (-kPi + 0.1)), 0.0, 1e-12);
  // Naive midpoint of the raw numbers would be near 0, the far side.
  EXPECT_GT(std::abs(c), 3.0);
  Eigen::Vector3d b(0.2, -0.1, 0.5);
  EXPECT_NEAR(PhaseBias(b), 0.2, 1e-15);
}

TEST(Circle, OnTheMarksNoBiasAndGVanishesForBetaAboveTheError) {
  CircleConfig c;
  CircleState s = MakeCircleState(c, 3.0);
  const CircleOutput o = Step(c, s, Slots(c, 3.0), 3.0, 0.01);
  EXPECT_NEAR(o.theta_bias, 0.0, 1e-12);
  EXPECT_NEAR(o.e_form.norm(), 0.0, 1e-12);
  EXPECT_NEAR(o.e_track.norm(), 0.0, 1e-12);
  EXPECT_NEAR(o.g, 0.5 * (std::tanh(-2 * c.alpha * c.beta) + 1), 1e-12);
  // g -> 0 as beta rises above the (zero) error.
  double last = 1.0;
  for (double beta : {0.01, 0.04, 0.1, 0.3}) {
    CircleConfig cb = c;
    cb.beta = beta;
    CircleState sb = MakeCircleState(cb, 3.0);
    const double g = Step(cb, sb, Slots(cb, 3.0), 3.0, 0.01).g;
    EXPECT_LT(g, last);
    last = g;
  }
  EXPECT_LT(last, 1e-12);
}

TEST(Circle, WaypointsAreOnTheCircleAtConstantHeading) {
  CircleConfig c;
  c.adaptive = false;
  CircleState s = MakeCircleState(c);
  const double t = 2.7;
  const CircleOutput o = Step(c, s, Slots(c, 0.0), t, 0.01);
  for (int i = 0; i < c.N; ++i) {
    const double th = c.omega_radps * t + 2 * kPi * i / c.N;  // (6.9)
    EXPECT_NEAR(Wrap(o.theta_cmd[i] - th), 0.0, 1e-12);
    EXPECT_NEAR(o.waypoints[i].x_m, c.radius_m * std::cos(th), 1e-12);
    EXPECT_NEAR(o.waypoints[i].y_m, c.radius_m * std::sin(th), 1e-12);
    EXPECT_EQ(o.waypoints[i].z_m, c.height_m);
    EXPECT_EQ(o.waypoints[i].psi_rad, 0.0);
    EXPECT_NEAR(o.waypoints[i].vx_mps, -c.radius_m * c.omega_radps * std::sin(th), 1e-12);
  }
}

TEST(Circle, BaselineHasNoBiasNoSlowdown) {
  CircleConfig c;
  c.adaptive = false;
  CircleState s = MakeCircleState(c);
  const CircleOutput o = Step(c, s, Slots(c, 1.0, {0.0, -1.0, 0.0, 0.0}), 1.0, 0.01);
  EXPECT_EQ(o.theta_bias, 0.0);
  EXPECT_EQ(o.g, 0.0);
  EXPECT_NEAR(o.e_track[1], -1.0, 1e-12);  // errors still reported
  EXPECT_DOUBLE_EQ(s.eta, 1.01);
}

// The readings the thesis's errors are made of: (6.11) is a phase error, so
// a vehicle off its slot radially but on its phase has none, where its
// distance to the waypoint is the radial offset; (6.10) compares phase
// differences, so a lag every vehicle shares gives no formation error while
// each vehicle's (6.11) error is that lag.
TEST(Circle, ARadialOffsetOnTheSlotsPhaseHasNoTrackingErrorAndACommonLagNoFormationError) {
  for (bool adaptive : {false, true}) {
    CircleConfig c;
    c.adaptive = adaptive;
    CircleState s = MakeCircleState(c);
    std::vector<Eigen::Vector3d> p = Slots(c, 1.0);
    p[1] *= 2.0 / c.radius_m;  // 2 m out on its slot's phase, 0.5 m from its waypoint
    p[1].z() = c.height_m;
    const CircleOutput o = Step(c, s, p, 1.0, 0.01);
    for (int i = 0; i < c.N; ++i) EXPECT_NEAR(o.e_track[i], 0.0, 1e-12) << i << " adaptive " << adaptive;
    for (int i = 0; i < c.N; ++i) EXPECT_NEAR(o.e_form[i], 0.0, 1e-12) << i << " adaptive " << adaptive;
    const Waypoint& w = o.waypoints[1];
    EXPECT_NEAR(std::hypot(p[1].x() - w.x_m, p[1].y() - w.y_m), 0.5, 1e-9);

    CircleState s2 = MakeCircleState(c);
    const CircleOutput lag = Step(c, s2, Slots(c, 1.0, {-0.3, -0.3, -0.3, -0.3}), 1.0, 0.01);
    for (int i = 0; i < c.N; ++i) {
      EXPECT_NEAR(lag.e_form[i], 0.0, 1e-12) << i << " adaptive " << adaptive;
      if (!adaptive) {
        EXPECT_NEAR(lag.e_track[i], -0.3, 1e-12) << i;
      }
    }
  }
}

TEST(Circle, OneLaggingVehicleBiasShrinksTheLargestFormationError) {
  CircleConfig c;
  c.beta = 10.0;       // keep g ~ 0 so only the bias acts
  c.bias_self = true;  // (6.12) literally: the lagging vehicle's command moves too
  CircleState s = MakeCircleState(c, 1.0);
  const double delta = 0.4;
  const auto p = Slots(c, 1.0, {0.0, 0.0, -delta, 0.0});
  const CircleOutput o = Step(c, s, p, 1.0, 0.01);
  EXPECT_NEAR(o.theta_bias, -delta / 2, 1e-12);
  EXPECT_NEAR(o.e_track.cwiseAbs().maxCoeff(), delta / 2, 1e-12);
  EXPECT_NEAR(o.e_form.cwiseAbs().maxCoeff(), delta, 1e-12);
  // The healthy vehicles at their new commands: the largest formation error halves.
  auto p2 = p;
  for (int i : {0, 1, 3}) p2[i] = OnCircle(c, o.theta_cmd[i]);
  CircleState s2 = s;
  const CircleOutput o2 = Step(c, s2, p2, 1.01, 0.01);
  EXPECT_NEAR(o2.e_form.cwiseAbs().maxCoeff(), delta / 2, 1e-9);
  // Repeating, the formation converges onto the lagging vehicle's phase.
  for (int k = 0; k < 40; ++k) {
    const CircleOutput ok = Step(c, s2, p2, 0.0, 0.0);
    for (int i : {0, 1, 3}) p2[i] = OnCircle(c, ok.theta_cmd[i]);
  }
  // ...i.e. onto the lagging vehicle's offset from its slot at the current eta.
  const double offset = Wrap(Phase(p[2]) - (c.omega_radps * s2.eta + 2 * kPi * 2 / c.N));
  EXPECT_NEAR(offset, -delta - c.omega_radps * (s2.eta - 1.0), 1e-12);
  EXPECT_NEAR(s2.theta_bias, offset, 1e-6);
  EXPECT_NEAR(PhaseFormationErrors(Eigen::Vector4d(Phase(p2[0]), Phase(p2[1]), Phase(p2[2]), Phase(p2[3])))
                  .cwiseAbs()
                  .maxCoeff(),
              0.0, 1e-6);
}

TEST(Circle, LiteralFormationErrorSourceIsZeroForASymmetricLag) {
  CircleConfig c;
  c.bias_source = BiasSource::kFormationErrors;
  CircleState s = MakeCircleState(c, 1.0);
  const CircleOutput o = Step(c, s, Slots(c, 1.0, {0.0, 0.0, -0.4, 0.0}), 1.0, 0.01);
  EXPECT_NEAR(o.theta_bias, 0.0, 1e-12);  // e = (0, +0.4, -0.4, 0)
  // Two lagging vehicles: e = (0, 0.4, -0.2, -0.2) -> midpoint 0.1.
  CircleState s2 = MakeCircleState(c, 1.0);
  const CircleOutput o2 = Step(c, s2, Slots(c, 1.0, {0.0, 0.0, -0.4, -0.2}), 1.0, 0.01);
  EXPECT_NEAR(o2.theta_bias, 0.1, 1e-12);
}

// The scenario default reads (6.4) over the offsets from
// the slots less the formation's common offset. A lag every vehicle shares
// gives no bias (the formation neither stalls nor drifts); one vehicle
// behind its slot moves every command back toward it by half its lag, so
// the vehicle trailing it yields: its command moves clockwise, behind its
// unbiased slot, as in the thesis's flight test (section 6.4).
TEST(Circle, RelativeOffsetBiasYieldsToOneLaggingVehicleAndIgnoresACommonLag) {
  CircleConfig c;
  c.N = 4;
  c.bias_source = BiasSource::kRelativeOffsets;
  CircleState common = MakeCircleState(c, 1.0);
  const CircleOutput o0 = Step(c, common, Slots(c, 1.0, {-0.2, -0.2, -0.2, -0.2}), 1.0, 0.01);
  EXPECT_NEAR(o0.theta_bias, 0.0, 1e-12);
  CircleState s = MakeCircleState(c, 1.0);
  const CircleOutput o = Step(c, s, Slots(c, 1.0, {0.0, 0.0, -0.4, 0.0}), 1.0, 0.01);
  EXPECT_NEAR(o.theta_bias, -0.2, 1e-12);
  // Vehicle 1 trails vehicle 2 (counter-clockwise motion): its command is
  // now behind (clockwise of) its unbiased slot.
  const double slot1 = c.omega_radps * 1.0 + 2 * M_PI * 1 / 4;
  EXPECT_LT(Wrap(o.theta_cmd[1] - slot1), -0.19);
  // The literal reading gives no bias for the same lag.
  CircleConfig lit = c;
  lit.bias_source = BiasSource::kFormationErrors;
  CircleState sl = MakeCircleState(lit, 1.0);
  EXPECT_NEAR(Step(lit, sl, Slots(lit, 1.0, {0.0, 0.0, -0.4, 0.0}), 1.0, 0.01).theta_bias, 0.0, 1e-12);
}

// Four vehicles, g held at 0 (only the bias acts), the bias from `source`.
CircleConfig BiasOnly(BiasSource source, bool self) {
  CircleConfig c;
  c.N = 4;
  c.beta = 10.0;
  c.bias_source = source;
  c.bias_self = self;
  return c;
}

// bias_self false: the vehicle the others yield to (the one furthest from
// their median offset) keeps its unbiased slot; the others move by f.
TEST(Circle, WithoutBiasSelfTheVehicleTheOthersYieldToKeepsItsOwnSlot) {
  for (bool self : {true, false}) {
    const CircleConfig c = BiasOnly(BiasSource::kRelativeOffsets, self);
    CircleState s = MakeCircleState(c, 1.0);
    const CircleOutput o = Step(c, s, Slots(c, 1.0, {0.0, 0.0, -0.4, 0.0}), 1.0, 0.01);
    EXPECT_NEAR(o.theta_bias, -0.2, 1e-12);
    for (int i = 0; i < c.N; ++i) {
      const double slot = c.omega_radps * 1.0 + 2 * kPi * i / c.N;
      const double moved = Wrap(o.theta_cmd[i] - slot);
      EXPECT_NEAR(moved, (i == 2 && !self) ? 0.0 : -0.2, 1e-12) << "vehicle " << i << " self " << self;
    }
  }
}

// An offset every vehicle shares yields to nobody: under the slot-offset
// bias every command moves by it with bias_self false as with true, and no
// vehicle keeps a tracking error; with one vehicle further off, that one
// moves by the shared offset only, the others by f.
TEST(Circle, ACommonOffsetMovesEveryCommandAlikeWithOrWithoutBiasSelf) {
  for (bool self : {true, false}) {
    const CircleConfig c = BiasOnly(BiasSource::kSlotOffsets, self);
    CircleState s = MakeCircleState(c, 1.0);
    const CircleOutput o = Step(c, s, Slots(c, 1.0, {0.3, 0.3, 0.3, 0.3}), 1.0, 0.01);
    for (int i = 0; i < c.N; ++i) EXPECT_NEAR(o.e_track[i], 0.0, 1e-12) << "vehicle " << i << " self " << self;
    CircleState s2 = MakeCircleState(c, 1.0);
    const CircleOutput one = Step(c, s2, Slots(c, 1.0, {0.3, 0.3, -0.1, 0.3}), 1.0, 0.01);
    EXPECT_NEAR(one.theta_bias, 0.1, 1e-12);  // the min-max centre of 0.3 and -0.1
    for (int i = 0; i < c.N; ++i) {
      const double moved = Wrap(one.theta_cmd[i] - (c.omega_radps * 1.0 + 2 * kPi * i / c.N));
      EXPECT_NEAR(moved, (i == 2 && !self) ? 0.3 : 0.1, 1e-12) << "vehicle " << i << " self " << self;
    }
  }
}

TEST(Circle, TheBiasJumpsWhereOneVehiclesOffsetCrossesPiUnlessItsRateIsBounded) {
  // Vehicle 2 is left behind by almost half a lap and falls further back,
  // through -pi, while the others hold their slots: the min-max centre
  // (6.14) jumps from about -pi/2 to about +pi/2.
  auto largest_step = [](double rate) {
    CircleConfig c;
    c.N = 4;
    c.bias_source = BiasSource::kRelativeOffsets;
    c.bias_rate_radps = rate;
    const double dt = 0.01;
    CircleState s = MakeCircleState(c, 1.0);
    double prev = 0.0, worst = 0.0;
    for (int k = 0; k < 400; ++k) {
      const double lag = -2.9 - 0.002 * k;  // -2.9 to -3.7 rad
      s.eta = 1.0;                          // hold the clock: only the lag moves
      const CircleOutput o = Step(c, s, Slots(c, 1.0, {0.0, 0.0, lag, 0.0}), 1.0, dt);
      if (k > 0) worst = std::max(worst, std::abs(Wrap(o.theta_bias - prev)));
      prev = o.theta_bias;
    }
    return worst;
  };
  EXPECT_GT(largest_step(std::numeric_limits<double>::infinity()), 2.5);  // (6.14) as written
  EXPECT_LE(largest_step(0.8), 0.8 * 0.01 * (1 + 1e-12));
}

TEST(Circle, ABiasRateBoundThatIsNotReachedChangesNothing) {
  CircleConfig a, b;
  b.bias_rate_radps = 0.8;
  CircleState sa = MakeCircleState(a, 1.0), sb = MakeCircleState(b, 1.0);
  for (int k = 0; k < 50; ++k) {
    const double t = 1.0 + 0.01 * k;
    const auto p = Slots(a, t, {0.0, 0.0, -0.001 * k, 0.0});  // a slow lag: bias rate 0.05 rad/s
    const CircleOutput oa = Step(a, sa, p, t, 0.01), ob = Step(b, sb, p, t, 0.01);
    EXPECT_EQ(oa.theta_bias, ob.theta_bias);
    EXPECT_EQ(oa.waypoints[0].x_m, ob.waypoints[0].x_m);
  }
}

TEST(Circle, TheSlotsAccelerationIsCentripetalAndTheBiasRateIsFedForwardWhenAsked) {
  // A lag that grows at 0.1 rad/s moves the relative-offset bias at -0.05
  // rad/s (half of it, N = 4). With bias_velocity the waypoints' velocity
  // is that of the moved command, r (omega + df/dt) along the circle.
  for (bool fed : {false, true}) {
    CircleConfig c;
    c.N = 4;
    c.beta = 10.0;  // g = 0: the clock runs at omega
    c.bias_source = BiasSource::kRelativeOffsets;
    c.bias_velocity = fed;
    c.bias_self = true;  // every command moves with f, the lagging vehicle's too
    CircleState s = MakeCircleState(c, 1.0);
    CircleOutput o;
    for (int k = 0; k < 10; ++k) {
      const double t = 1.0 + 0.01 * k;
      o = Step(c, s, Slots(c, t, {0.0, 0.0, -0.001 * k, 0.0}), t, 0.01);
    }
    const double rate = c.omega_radps + (fed ? -0.05 : 0.0);
    for (int i = 0; i < c.N; ++i) {
      const double th = o.theta_cmd[i];
      const Waypoint& w = o.waypoints[i];
      EXPECT_NEAR(w.vx_mps, -c.radius_m * std::sin(th) * rate, 1e-9) << "vehicle " << i << " fed " << fed;
      EXPECT_NEAR(w.vy_mps, c.radius_m * std::cos(th) * rate, 1e-9) << "vehicle " << i << " fed " << fed;
      // Toward the centre at r rate^2, the slot's own turn.
      EXPECT_NEAR(w.ax_mps2, -c.radius_m * std::cos(th) * rate * rate, 1e-9);
      EXPECT_NEAR(w.ay_mps2, -c.radius_m * std::sin(th) * rate * rate, 1e-9);
    }
  }
}

TEST(Circle, BiasIsSaturatedAtThetaMax) {
  CircleConfig c;
  c.beta = 10.0;
  c.theta_max_rad = 0.1;
  CircleState s = MakeCircleState(c, 1.0);
  const CircleOutput o = Step(c, s, Slots(c, 1.0, {0.0, 0.0, -0.6, 0.0}), 1.0, 0.01);
  EXPECT_NEAR(o.theta_bias_raw, -0.3, 1e-12);
  EXPECT_NEAR(o.theta_bias, -0.1, 1e-12);  // (6.13)
}

TEST(Circle, EtaStopsAdvancingWhenTrackingIsPoor) {
  CircleConfig c;
  const double dt = 0.01;
  CircleState good = MakeCircleState(c, 2.0);
  Step(c, good, Slots(c, 2.0), 2.0, dt);
  EXPECT_NEAR(good.eta - 2.0, dt, 1e-3 * dt);
  // Two vehicles 1 rad off in opposite directions (the bias cannot absorb it).
  CircleState bad = MakeCircleState(c, 2.0);
  const CircleOutput o = Step(c, bad, Slots(c, 2.0, {1.0, 0.0, -1.0, 0.0}), 2.0, dt);
  EXPECT_NEAR(o.cost, 2.0, 1e-12);
  EXPECT_GT(o.g, 1.0 - 1e-12);
  EXPECT_LT(bad.eta - 2.0, 1e-12 * dt);
  for (const Waypoint& w : o.waypoints) EXPECT_LT(std::hypot(w.vx_mps, w.vy_mps), 1e-9);
}

TEST(Circle, GWeightsVehiclesByQ) {
  CircleConfig c;
  c.beta = 10.0;
  c.Q = Eigen::Vector4d(1.0, 0.0, 0.0, 0.0);
  CircleState s = MakeCircleState(c, 0.0);
  // Vehicles 0 and 2 at +-0.3: bias 0, e_track = (0.3, 0, -0.3, 0); only vehicle 0 counts.
  const CircleOutput o = Step(c, s, Slots(c, 0.0, {0.3, 0.0, -0.3, 0.0}), 0.0, 0.01);
  EXPECT_NEAR(o.cost, 0.09, 1e-12);
}

TEST(Circle, BadConfigNamesTheField) {
  auto expect_field = [](const CircleConfig& c, const std::string& field) {
    try {
      c.validate();
      ADD_FAILURE() << "no error for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).rfind(field + ":", 0), 0u) << e.what();
    }
  };
  const CircleConfig ok;
  EXPECT_NO_THROW(ok.validate());
  CircleConfig b = ok;
  b.N = 1;
  expect_field(b, "N");
  b = ok;
  b.radius_m = 0.0;
  expect_field(b, "radius_m");
  b = ok;
  b.alpha = -2.0;
  expect_field(b, "alpha");
  b = ok;
  b.beta = -0.1;
  expect_field(b, "beta");
  b = ok;
  b.theta_max_rad = 4.0;
  expect_field(b, "theta_max_rad");
  b = ok;
  b.bias_rate_radps = 0.0;
  expect_field(b, "bias_rate_radps");
  b = ok;
  b.omega_radps = NAN;
  expect_field(b, "omega_radps");
  b = ok;
  b.Q = Eigen::VectorXd::Ones(3);
  expect_field(b, "Q");
  b = ok;
  b.N = 0;
  EXPECT_THROW(MakeCircleState(b), std::invalid_argument);
  CircleState s = MakeCircleState(ok);
  EXPECT_THROW(Step(ok, s, std::vector<Eigen::Vector3d>(3), 0.0, 0.01), std::invalid_argument);
}

// ---- CircleSlots: what a mission manager changes (formation/mission.h) ----

// Bit for bit: an outer loop flown with default slots is the law as written.
TEST(CircleSlotsTest, DefaultSlotsFlyTheLawAsWrittenBitForBit) {
  for (bool adaptive : {true, false})
    for (BiasSource src : {BiasSource::kSlotOffsets, BiasSource::kRelativeOffsets, BiasSource::kFormationErrors}) {
      CircleConfig c;
      c.adaptive = adaptive;
      c.bias_source = src;
      CircleState a = MakeCircleState(c, 0.0), b = a;
      const CircleSlots dflt;
      for (int k = 0; k < 300; ++k) {
        const double t = 0.01 * k;
        const auto p = Slots(c, 0.9 * t, {0.3 * std::sin(t), -0.2 * t, 0.1, 0.05 * std::cos(3 * t)});
        const CircleOutput oa = Step(c, a, p, t, 0.01), ob = Step(c, b, p, t, 0.01, &dflt);
        ASSERT_EQ(oa.theta_bias, ob.theta_bias) << k;
        ASSERT_EQ(oa.g, ob.g) << k;
        for (int i = 0; i < c.N; ++i) {
          ASSERT_EQ(oa.waypoints[i].x_m, ob.waypoints[i].x_m) << k;
          ASSERT_EQ(oa.waypoints[i].vy_mps, ob.waypoints[i].vy_mps) << k;
          ASSERT_EQ(oa.e_form[i], ob.e_form[i]) << k;
        }
        ASSERT_EQ(a.eta, b.eta) << k;
      }
    }
}

TEST(CircleSlotsTest, UnequalSlotsAreTheirOwnFormation) {
  CircleConfig c;
  CircleSlots sl;
  sl.phase_rad = Eigen::Vector4d(0.0, 2.0, 3.0, 4.5);
  sl.radius_m = Eigen::Vector4d(1.5, 2.0, 1.5, 1.5);
  CircleState s = MakeCircleState(c, 1.0);
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < 4; ++i) p.push_back(OnCircle(c, c.omega_radps * 1.0 + sl.phase_rad[i]));
  const CircleOutput o = Step(c, s, p, 1.0, 0.01, &sl);
  EXPECT_NEAR(o.e_form.norm(), 0.0, 1e-12);  // on the new slots: in formation
  EXPECT_NEAR(o.theta_bias, 0.0, 1e-12);
  EXPECT_NEAR(std::hypot(o.waypoints[1].x_m, o.waypoints[1].y_m), 2.0, 1e-12);  // its own radius
  EXPECT_NEAR(Wrap(std::atan2(o.waypoints[2].y_m, o.waypoints[2].x_m) - (c.omega_radps + 3.0)), 0.0, 1e-12);
  // On the equal slots instead, the same vehicles are out of formation.
  CircleState s2 = MakeCircleState(c, 1.0);
  EXPECT_GT(Step(c, s2, p, 1.0, 0.01).e_form.norm(), 0.5);
}

TEST(CircleSlotsTest, AnInactiveVehicleIsInNeitherTheBiasNorTheCost) {
  CircleConfig c;
  c.beta = 10.0;
  CircleSlots sl;
  sl.active = {1, 0, 1, 1};
  CircleState s = MakeCircleState(c, 1.0), ref = s;
  // Vehicle 1 far behind its slot: with it inactive the others feel nothing.
  const auto p = Slots(c, 1.0, {0.0, -1.2, 0.0, 0.0});
  const CircleOutput o = Step(c, s, p, 1.0, 0.01, &sl);
  EXPECT_NEAR(o.theta_bias, 0.0, 1e-12);
  EXPECT_NEAR(o.cost, 0.0, 1e-12);
  EXPECT_EQ(o.e_form[1], 0.0);
  EXPECT_NEAR(o.e_form[0], 0.0, 1e-12);  // 0 pairs with 2 across the gap, against their slots
  // Active, the same vehicle pulls the bias and the cost.
  const CircleOutput r = Step(c, ref, p, 1.0, 0.01);
  EXPECT_LT(r.theta_bias, -0.3);
  EXPECT_GT(r.cost, 0.5);
}

TEST(CircleSlotsTest, RateScalesTheMissionsClockInBothOuterLoops) {
  for (bool adaptive : {true, false}) {
    CircleConfig c;
    c.adaptive = adaptive;
    c.beta = 10.0;  // g about 0: the advance is the rate alone
    CircleSlots half;
    half.rate = 0.5;
    CircleState s = MakeCircleState(c, 0.0);
    CircleOutput o;
    for (int k = 0; k < 100; ++k) o = Step(c, s, Slots(c, s.eta), 0.01 * k, 0.01, &half);
    EXPECT_NEAR(s.eta, 0.5, 1e-6) << adaptive;  // 1 s at half rate
    EXPECT_NEAR(std::hypot(o.waypoints[0].vx_mps, o.waypoints[0].vy_mps), 0.5 * c.omega_radps * c.radius_m, 1e-6);
    if (!adaptive) {
      EXPECT_NEAR(s.lag_s, 0.5, 1e-12);
      // Back at full rate the baseline's clock runs with t again, 0.5 s behind.
      o = Step(c, s, Slots(c, 0.5), 1.0, 0.01);
      EXPECT_NEAR(o.eta, 0.5, 1e-12);
    }
  }
}

TEST(CircleSlotsTest, BadSlotsNameTheField) {
  CircleConfig c;
  CircleState s = MakeCircleState(c);
  auto expect_field = [&](const CircleSlots& sl, const std::string& field) {
    try {
      Step(c, s, Slots(c, 0.0), 0.0, 0.01, &sl);
      ADD_FAILURE() << "no error for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).rfind(field + ":", 0), 0u) << e.what();
    }
  };
  CircleSlots b;
  b.phase_rad = Eigen::Vector3d::Zero();
  expect_field(b, "slots.phase_rad");
  b = CircleSlots{};
  b.radius_m = Eigen::Vector4d(1, 1, 0, 1);
  expect_field(b, "slots.radius_m");
  b = CircleSlots{};
  b.active = {0, 0, 0, 0};
  expect_field(b, "slots.active");
  b = CircleSlots{};
  b.rate = -0.1;  // 0 is the start ramp's first step; below it is refused
  expect_field(b, "slots.rate");
}

}  // namespace
}  // namespace raven::formation
