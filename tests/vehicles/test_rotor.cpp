// Rotor model and mixer.
#include "vehicles/rotor.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "engine/random.h"

namespace raven::vehicles {
namespace {

RotorSetModel Model() { return RotorSetModel::FromParams(QuadrotorParams{}, 9.81); }

TEST(Rotor, ThrustStepFollowsFirstOrderMotorResponse) {
  const RotorSetModel m = Model();
  RotorSetState s = SteadyRotors(m, Vec4::Zero());
  const double tau = m.params.motor_tau_s, dt = 1e-3, step = 1.5;
  for (int k = 1; k <= 300; ++k) {
    StepRotors(m, Vec4::Constant(step), Eigen::Vector3d::Zero(), dt, s);
    const double expected = step * (1.0 - std::exp(-k * dt / tau));
    ASSERT_NEAR(s.thrust_N[0], expected, 1e-12) << "step " << k;
  }
  // One time constant in: 63.2% of the step.
  RotorSetState s2 = SteadyRotors(m, Vec4::Zero());
  for (int k = 0; k < 50; ++k) StepRotors(m, Vec4::Constant(step), Eigen::Vector3d::Zero(), dt, s2);
  EXPECT_NEAR(s2.thrust_N[0] / step, 1.0 - std::exp(-1.0), 1e-9);
}

TEST(Rotor, CommandsSaturateAtZeroAndMaximum) {
  const RotorSetModel m = Model();
  RotorSetState s = SteadyRotors(m, Vec4::Constant(1.0));
  for (int k = 0; k < 2000; ++k) StepRotors(m, Vec4(-5.0, 100.0, 1.0, 1.0), Eigen::Vector3d::Zero(), 1e-3, s);
  EXPECT_NEAR(s.thrust_N[0], 0.0, 1e-9);
  EXPECT_NEAR(s.thrust_N[1], m.max_thrust_N, 1e-9);
  EXPECT_GE(s.thrust_N.minCoeff(), 0.0);
}

TEST(Rotor, FailedRotorGivesLambdaTimesCommandedThrust) {
  const RotorSetModel m = Model();
  RotorSetState s = SteadyRotors(m, Vec4::Constant(1.2));
  s.lambda = Vec4(0.25, 1.0, 1.0, 1.0);
  const RotorWrench w = StepRotors(m, Vec4::Constant(1.2), Eigen::Vector3d::Zero(), 1e-3, s);
  EXPECT_NEAR(w.f_B[0].z(), 0.25 * 1.2, 1e-12);
  EXPECT_NEAR(w.f_B[1].z(), 1.2, 1e-12);
  EXPECT_NEAR(s.effective_thrust()[0], 0.3, 1e-12);
}

TEST(Rotor, DragTorquesCancelAtHoverAndYawFollowsMixer) {
  const RotorSetModel m = Model();
  const Vec4 hover = Vec4::Constant(1.2);
  RotorSetState s = SteadyRotors(m, hover);
  RotorWrench w = StepRotors(m, hover, Eigen::Vector3d::Zero(), 1e-3, s);
  EXPECT_NEAR(w.tau_B.norm(), 0.0, 1e-12);
  // Steady unequal thrusts: the body's yaw torque is U4 of the unmixed thrusts.
  const Vec4 T(1.4, 1.0, 1.4, 1.0);
  s = SteadyRotors(m, T);
  w = StepRotors(m, T, Eigen::Vector3d::Zero(), 1e-3, s);
  EXPECT_NEAR(w.tau_B.z(), Unmix(m, T)[3], 1e-12);
  EXPECT_GT(w.tau_B.z(), 0.0);  // the clockwise pair dominates: +z reaction
}

TEST(Rotor, GyroscopicTorqueMatchesTheJrOmegaTermsOf31) {
  const RotorSetModel m = Model();
  const Vec4 T(1.4, 1.0, 1.4, 1.0);  // unequal speeds: net rotor momentum
  RotorSetState s = SteadyRotors(m, T);
  const Eigen::Vector3d w_B(0.3, -0.2, 0.0);
  const RotorWrench w = StepRotors(m, T, w_B, 1e-3, s);
  double omega_R = 0;
  for (int i = 0; i < 4; ++i) omega_R += m.spin[i] * s.speed_radps[i];
  const double JR = m.params.rotor_inertia_kgm2;
  EXPECT_NE(omega_R, 0.0);
  EXPECT_NEAR(w.tau_B.x(), -JR * w_B.y() * omega_R, 1e-12);  // -J_R theta' Omega_R
  EXPECT_NEAR(w.tau_B.y(), JR * w_B.x() * omega_R, 1e-12);   // +J_R phi' Omega_R
}

TEST(Rotor, SpinUpReactionOpposesRotorAcceleration) {
  const RotorSetModel m = Model();
  RotorSetState s = SteadyRotors(m, Vec4::Constant(1.0));
  // Only the counter-clockwise pair speeds up: the body is pushed clockwise.
  const RotorWrench w = StepRotors(m, Vec4(1.0, 2.0, 1.0, 2.0), Eigen::Vector3d::Zero(), 1e-3, s);
  const double drag = -m.params.drag_torque_ratio_m * (s.thrust_N[1] + s.thrust_N[3] - s.thrust_N[0] - s.thrust_N[2]);
  EXPECT_LT(w.tau_B.z() - drag, 0.0);
}

TEST(Mixer, MixThenUnmixRoundTrips) {
  const RotorSetModel m = Model();
  engine::RandomStream rng(11, "test");
  for (int k = 0; k < 500; ++k) {
    const Vec4 U(rng.uniform(0, 8), rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-0.02, 0.02));
    const Vec4 back = Unmix(m, MixUnclamped(m, U));
    EXPECT_LT((back - U).norm(), 1e-12);
    const Vec4 T(rng.uniform(0, 2), rng.uniform(0, 2), rng.uniform(0, 2), rng.uniform(0, 2));
    EXPECT_LT((MixUnclamped(m, Unmix(m, T)) - T).norm(), 1e-12);
  }
}

TEST(Mixer, FeasibleCommandsPassUnchanged) {
  const RotorSetModel m = Model();
  const Vec4 U(4.9, 0.2, -0.1, 0.005);
  EXPECT_LT((Unmix(m, Mix(m, U)) - U).norm(), 1e-12);
}

TEST(Mixer, SaturatesRatherThanCommandingNegativeThrust) {
  const RotorSetModel m = Model();
  engine::RandomStream rng(12, "test");
  for (int k = 0; k < 2000; ++k) {
    const Vec4 U(rng.uniform(-2, 15), rng.uniform(-6, 6), rng.uniform(-6, 6), rng.uniform(-0.5, 0.5));
    const Vec4 T = Mix(m, U);
    ASSERT_GE(T.minCoeff(), 0.0);
    ASSERT_LE(T.maxCoeff(), m.max_thrust_N + 1e-12);
    const Vec4 got = Unmix(m, T);
    // Roll and pitch keep their sign (never reversed by saturation).
    if (std::abs(U[1]) > 1e-9) {
      EXPECT_GE(got[1] * U[1], -1e-12);
    }
    if (std::abs(U[2]) > 1e-9) {
      EXPECT_GE(got[2] * U[2], -1e-12);
    }
  }
}

TEST(Mixer, RollAndPitchKeepPriorityOverCollectiveAndYaw) {
  const RotorSetModel m = Model();
  // Full collective with a pitch demand: the collective gives way, pitch stays.
  const Vec4 U(4 * m.max_thrust_N, 0.0, -0.8, 0.04);
  const Vec4 got = Unmix(m, Mix(m, U));
  EXPECT_NEAR(got[2], -0.8, 1e-12);
  EXPECT_LT(got[0], U[0]);
  EXPECT_LT(std::abs(got[3]), std::abs(U[3]));
}

TEST(Mixer, MixIsExactlyMixUnclampedWheneverThatFits) {
  const RotorSetModel m = Model();
  const double Tmax = m.max_thrust_N;
  engine::RandomStream rng(13, "test");
  int feasible = 0;
  for (int k = 0; k < 5000; ++k) {
    // Commands of thrusts inside the range, and some wider ones.
    const Vec4 T(rng.uniform(0, Tmax), rng.uniform(0, Tmax), rng.uniform(0, Tmax), rng.uniform(0, Tmax));
    const Vec4 U = k % 2 ? Unmix(m, T)
                         : Vec4(rng.uniform(0, 4 * Tmax), rng.uniform(-Tmax, Tmax), rng.uniform(-Tmax, Tmax),
                                rng.uniform(-0.05, 0.05));
    const Vec4 exact = MixUnclamped(m, U);
    if (exact.minCoeff() < 0.0 || exact.maxCoeff() > Tmax) continue;
    ++feasible;
    const Vec4 got = Mix(m, U);
    for (int i = 0; i < 4; ++i) ASSERT_EQ(got[i], exact[i]) << "sample " << k << " rotor " << i;
  }
  EXPECT_GT(feasible, 2500);
}

TEST(Mixer, JustOutsideTheThrustRangeTheAllocationMeetsMixUnclamped) {
  // The pair allocation (not the exact shortcut) at the edge of the range:
  // continuous with the unsaturated mixer.
  const RotorSetModel m = Model();
  const double Tmax = m.max_thrust_N;
  engine::RandomStream rng(14, "test");
  for (int k = 0; k < 1000; ++k) {
    Vec4 T(rng.uniform(0, Tmax), rng.uniform(0, Tmax), rng.uniform(0, Tmax), rng.uniform(0, Tmax));
    T[k % 4] = k % 8 < 4 ? Tmax * (1 + 1e-9) : -1e-9;  // one rotor a hair outside
    const Vec4 got = Mix(m, Unmix(m, T));
    EXPECT_LT((got - T).cwiseAbs().maxCoeff(), 1e-8) << "sample " << k;
  }
}

TEST(Mixer, WithOneRotorPinnedAtMaximumByPitchTheCollectiveStillRaisesTotalThrust) {
  // A large nose-down pitch demand (as after a loss on rotor 1) pins rotor 1
  // at T_max. The old mixer shifted every rotor by the same amount, so total
  // thrust stopped at 4 (T_max - |U3| / 2); the pair allocator moves the
  // extra collective to the roll pair, which has room, and lets yaw go.
  const RotorSetModel m = Model();
  const double Tmax = m.max_thrust_N, U3 = -2.0;
  const Vec4 low = Mix(m, Vec4(6.0, 0.0, U3, 0.0));
  const Vec4 high = Mix(m, Vec4(7.0, 0.0, U3, 0.0));
  EXPECT_DOUBLE_EQ(low[0], Tmax);
  EXPECT_DOUBLE_EQ(high[0], Tmax);
  EXPECT_LT(4 * (Tmax - std::abs(U3) / 2), 6.0);  // the old mixer's ceiling, below both demands
  EXPECT_NEAR(low.sum(), 6.0, 1e-12);
  EXPECT_NEAR(high.sum(), 7.0, 1e-12);
  EXPECT_NEAR(Unmix(m, high)[2], U3, 1e-12);
  EXPECT_NE(Unmix(m, high)[3], 0.0);  // the yaw moment is what gave way
  // Beyond what the pairs can carry, the most they can: 4 T_max - |U3|.
  EXPECT_NEAR(Mix(m, Vec4(20.0, 0.0, U3, 0.0)).sum(), 4 * Tmax - std::abs(U3), 1e-12);
  EXPECT_NEAR(Unmix(m, Mix(m, Vec4(20.0, 0.0, U3, 0.0)))[2], U3, 1e-12);
}

TEST(Mixer, RollAndPitchAreDeliveredExactlyWheneverEachFitsAlone) {
  const RotorSetModel m = Model();
  const double Tmax = m.max_thrust_N;
  engine::RandomStream rng(15, "test");
  for (int k = 0; k < 5000; ++k) {
    const Vec4 U(rng.uniform(-2, 15), rng.uniform(-Tmax, Tmax), rng.uniform(-Tmax, Tmax), rng.uniform(-0.5, 0.5));
    const Vec4 got = Unmix(m, Mix(m, U));
    ASSERT_NEAR(got[1], U[1], 1e-12) << "sample " << k;
    ASSERT_NEAR(got[2], U[2], 1e-12) << "sample " << k;
  }
  // One that does not fit alone is delivered at its limit, the other exactly.
  const Vec4 got = Unmix(m, Mix(m, Vec4(5.0, -3 * Tmax, 0.7, 0.0)));
  EXPECT_NEAR(got[1], -Tmax, 1e-12);
  EXPECT_NEAR(got[2], 0.7, 1e-12);
}

TEST(Mixer, YawIsWhatGivesWayAndOnlyAsFarAsTheRotorLimitsForce) {
  const RotorSetModel m = Model();
  const double Tmax = m.max_thrust_N, tol = 1e-12;
  engine::RandomStream rng(16, "test");
  int yaw_short = 0;
  for (int k = 0; k < 5000; ++k) {
    const double U2 = rng.uniform(-Tmax, Tmax), U3 = rng.uniform(-Tmax, Tmax);
    const double lo = std::abs(U2) + std::abs(U3), hi = 4 * Tmax - lo;
    const Vec4 U(rng.uniform(lo, hi), U2, U3, rng.uniform(-0.2, 0.2));
    const Vec4 T = Mix(m, U);
    const Vec4 got = Unmix(m, T);
    // Attitude and lift are feasible here, so they are delivered exactly.
    ASSERT_NEAR(got[0], U[0], 1e-12) << "sample " << k;
    ASSERT_NEAR(got[1], U[1], 1e-12) << "sample " << k;
    ASSERT_NEAR(got[2], U[2], 1e-12) << "sample " << k;
    // Yaw falls short only where moving the collective between the pairs
    // toward it would push a rotor past a limit.
    if (got[3] < U[3] - 1e-12) {
      ++yaw_short;
      EXPECT_TRUE(std::max(T[0], T[2]) >= Tmax - tol || std::min(T[1], T[3]) <= tol) << "sample " << k;
    } else if (got[3] > U[3] + 1e-12) {
      ++yaw_short;
      EXPECT_TRUE(std::min(T[0], T[2]) <= tol || std::max(T[1], T[3]) >= Tmax - tol) << "sample " << k;
    }
  }
  EXPECT_GT(yaw_short, 500);  // the draw does saturate
}

TEST(Mixer, ThrustsStayWithinZeroAndMaximumForAnyCommand) {
  for (const double c : {0.016, 0.0}) {
    QuadrotorParams p;
    p.drag_torque_ratio_m = c;
    const RotorSetModel m = RotorSetModel::FromParams(p, 9.81);
    engine::RandomStream rng(17, "test");
    for (int k = 0; k < 5000; ++k) {
      const double s = k % 3 == 0 ? 100.0 : 1.0;  // some far outside any range
      const Vec4 U(s * rng.uniform(-5, 15), s * rng.uniform(-6, 6), s * rng.uniform(-6, 6), s * rng.uniform(-0.5, 0.5));
      const Vec4 T = Mix(m, U);
      ASSERT_GE(T.minCoeff(), 0.0) << "sample " << k;
      ASSERT_LE(T.maxCoeff(), m.max_thrust_N) << "sample " << k;
    }
  }
}

}  // namespace
}  // namespace raven::vehicles
