// Rotor model and mixer.
#include "vehicles/rotor.h"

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

}  // namespace
}  // namespace raven::vehicles
