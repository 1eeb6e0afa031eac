// The thesis's models as dynamics (vehicles/dynamics.h): (3.2)
// against its closed-form step responses, (3.1) and (3.2) against what they
// conserve, and the floor.
#include <gtest/gtest.h>

#include <cmath>

#include "vehicles/dynamics.h"
#include "vehicles/quadrotor.h"

namespace raven::vehicles {
namespace {

constexpr double kG = 9.81;
constexpr double kDt = 1e-3;

QuadrotorParams P() { return BuiltinParams("draganflyer"); }

// Hover thrust plus a step: U1 = m g + dU1, torques tau_B, held for T seconds.
ModelState Fly(Dynamics d, double dU1, const Eigen::Vector3d& tau, double T,
               ModelState s = MakeModelState({0, 0, 0}, 0)) {
  const QuadrotorParams p = P();
  BodyWrench w;
  w.thrust_N = p.mass_kg * kG + dU1;
  w.tau_B = tau;
  const int n = static_cast<int>(std::lround(T / kDt));
  for (int k = 0; k < n; ++k) {
    if (d == Dynamics::Linear)
      StepLinear(p, kG, w, Eigen::Vector3d::Zero(), kDt, s);
    else
      StepNonlinear(p, kG, w, Eigen::Vector3d::Zero(), kDt, s);
  }
  return s;
}

// (3.2)'s responses to a step in each input from rest in hover: z = dU1/m t^2/2;
// phi = a t^2/2 with y = -g a t^4/24; theta = a t^2/2 with x = g a t^4/24;
// psi = a t^2/2; nothing else moves.
TEST(Dynamics, LinearMatchesTheClosedFormStepResponsesOf32) {
  const QuadrotorParams p = P();
  const double T = 2.0;
  {
    const ModelState s = Fly(Dynamics::Linear, 0.3, Eigen::Vector3d::Zero(), T);
    EXPECT_NEAR(s.p_W.z(), 0.3 / p.mass_kg * T * T / 2, 1e-9);
    EXPECT_NEAR(s.v_W.z(), 0.3 / p.mass_kg * T, 1e-9);
    EXPECT_NEAR(s.p_W.head<2>().norm() + s.rpy.norm(), 0.0, 1e-12);
  }
  {
    const double tau = 2e-4, a = tau / p.Ixx_kgm2;
    const ModelState s = Fly(Dynamics::Linear, 0.0, Eigen::Vector3d(tau, 0, 0), T);
    EXPECT_NEAR(s.rpy.x(), a * T * T / 2, 1e-9);
    EXPECT_NEAR(s.rpy_dot.x(), a * T, 1e-9);
    EXPECT_NEAR(s.p_W.y(), -kG * a * std::pow(T, 4) / 24, 1e-9);
    EXPECT_NEAR(s.v_W.y(), -kG * a * std::pow(T, 3) / 6, 1e-9);
    EXPECT_NEAR(s.p_W.x(), 0.0, 1e-12);
    EXPECT_NEAR(s.p_W.z(), 0.0, 1e-12);
  }
  {
    const double tau = -3e-4, a = tau / p.Iyy_kgm2;
    const ModelState s = Fly(Dynamics::Linear, 0.0, Eigen::Vector3d(0, tau, 0), T);
    EXPECT_NEAR(s.rpy.y(), a * T * T / 2, 1e-9);
    EXPECT_NEAR(s.p_W.x(), kG * a * std::pow(T, 4) / 24, 1e-9);
    EXPECT_NEAR(s.v_W.x(), kG * a * std::pow(T, 3) / 6, 1e-9);
    EXPECT_NEAR(s.p_W.y(), 0.0, 1e-12);
  }
  {
    const double tau = 1e-4, a = tau / p.Izz_kgm2;
    const ModelState s = Fly(Dynamics::Linear, 0.0, Eigen::Vector3d(0, 0, tau), T);
    EXPECT_NEAR(s.rpy.z(), a * T * T / 2, 1e-9);
    EXPECT_NEAR(s.p_W.norm(), 0.0, 1e-12);
  }
}

// (3.2) as written vectors the thrust in the world frame: a pitch input at
// a heading of 0.7 rad moves the vehicle along world x as at heading 0.
// In the heading's frame it moves along the heading instead, by as much.
TEST(Dynamics, LinearVectorsTheThrustInTheWorldFrameOrTheHeadingsWhenAsked) {
  const QuadrotorParams p = P();
  BodyWrench w;
  w.thrust_N = p.mass_kg * kG;
  w.tau_B = Eigen::Vector3d(0, 2e-4, 0);
  ModelState world = MakeModelState({0, 0, 1}, 0.7), heading = world;
  for (int k = 0; k < 1000; ++k) {
    StepLinear(p, kG, w, Eigen::Vector3d::Zero(), kDt, world);
    StepLinear(p, kG, w, Eigen::Vector3d::Zero(), kDt, heading, true);
  }
  const double a = 2e-4 / p.Iyy_kgm2, x = kG * a / 24;  // x = g a t^4 / 24 at t = 1 s
  EXPECT_NEAR(world.p_W.x(), x, 1e-9);
  EXPECT_NEAR(world.p_W.y(), 0.0, 1e-12);
  EXPECT_NEAR(heading.p_W.x(), x * std::cos(0.7), 1e-9);
  EXPECT_NEAR(heading.p_W.y(), x * std::sin(0.7), 1e-9);
  EXPECT_NEAR(world.rpy.z(), 0.7, 1e-12);
}

// (3.1) and (3.2) agree to first order: for a small pitch input the
// responses differ by a fraction of the response that shrinks with it.
TEST(Dynamics, NonlinearAgreesWithLinearToFirstOrder) {
  double last = 1.0;
  for (double tau : {4e-4, 1e-4, 2.5e-5}) {
    const ModelState lin = Fly(Dynamics::Linear, 0.0, Eigen::Vector3d(0, tau, 0), 1.0);
    const ModelState non = Fly(Dynamics::Nonlinear, 0.0, Eigen::Vector3d(0, tau, 0), 1.0);
    const double rel = std::abs(non.p_W.x() - lin.p_W.x()) / std::abs(lin.p_W.x());
    EXPECT_LT(rel, last / 2) << tau;  // second-order terms: a quarter of the input, a quarter of the gap
    last = rel;
  }
  EXPECT_LT(last, 1e-3);
}

// Free fall: with no thrust every model falls as z0 - g t^2/2.
TEST(Dynamics, FreeFallIsExact) {
  for (Dynamics d : {Dynamics::Linear, Dynamics::Nonlinear}) {
    const QuadrotorParams p = P();
    const ModelState s = Fly(d, -p.mass_kg * kG, Eigen::Vector3d::Zero(), 1.5, MakeModelState({0, 0, 20}, 0.3));
    EXPECT_NEAR(s.p_W.z(), 20 - kG * 1.5 * 1.5 / 2, 1e-9) << DynamicsName(d);
    EXPECT_NEAR(s.v_W.z(), -kG * 1.5, 1e-9) << DynamicsName(d);
    EXPECT_NEAR(s.p_W.head<2>().norm(), 0.0, 1e-12) << DynamicsName(d);
  }
}

// Torque-free spin under (3.1): Euler's equations with the Euler rates as
// body rates conserve the rotational energy sum I_i w_i^2 / 2 and the
// squared momentum sum (I_i w_i)^2 (the coupling terms cancel in both); RK4
// keeps them to integration accuracy. A spin about one principal axis stays
// exactly that spin.
TEST(Dynamics, TorqueFreeSpinConservesEnergyAndMomentum) {
  const QuadrotorParams p = P();
  ModelState s = MakeModelState({0, 0, 5}, 0);
  s.rpy_dot = Eigen::Vector3d(0.05, -0.04, 0.3);
  const Eigen::Vector3d I(p.Ixx_kgm2, p.Iyy_kgm2, p.Izz_kgm2);
  auto energy = [&](const ModelState& m) { return 0.5 * I.cwiseProduct(m.rpy_dot.cwiseProduct(m.rpy_dot)).sum(); };
  auto momentum2 = [&](const ModelState& m) { return I.cwiseProduct(m.rpy_dot).squaredNorm(); };
  const double E0 = energy(s), L0 = momentum2(s);
  const ModelState e = Fly(Dynamics::Nonlinear, 0.0, Eigen::Vector3d::Zero(), 2.0, s);
  EXPECT_NEAR(energy(e) / E0, 1.0, 1e-9);
  EXPECT_NEAR(momentum2(e) / L0, 1.0, 1e-9);
  ModelState z = MakeModelState({0, 0, 5}, 0);
  z.rpy_dot = Eigen::Vector3d(0, 0, 2.0);
  for (Dynamics d : {Dynamics::Linear, Dynamics::Nonlinear}) {
    const ModelState e2 = Fly(d, 0.0, Eigen::Vector3d::Zero(), 2.0, z);
    EXPECT_EQ(e2.rpy_dot, Eigen::Vector3d(0, 0, 2.0)) << DynamicsName(d);
    EXPECT_NEAR(e2.rpy.z(), 4.0, 1e-12) << DynamicsName(d);
  }
}

// The rigid-body view of a model state: the Euler angles as the orientation
// (EulerZYX gives them back), and the angular velocity of those Euler rates.
TEST(Dynamics, BodyStateOfAModelStateRoundTrips) {
  ModelState s = MakeModelState({1, 2, 3}, 0.4);
  s.rpy = Eigen::Vector3d(0.1, -0.2, 0.4);
  s.rpy_dot = Eigen::Vector3d(0.0, 0.0, 0.5);
  const engine::BodyState b = ToBodyState(s);
  EXPECT_LT((EulerZYX(b.q_WB) - s.rpy).norm(), 1e-12);
  EXPECT_LT((b.w_WB_W - Eigen::Vector3d(0, 0, 0.5)).norm(), 1e-12);  // a pure yaw rate is about world z
  EXPECT_EQ(b.p_WB, s.p_W);
}

// The floor: a model vehicle coming down onto it stops with its box on the
// floor, and the impact speed is what it came down at.
TEST(Dynamics, TheFloorStopsAModelVehicle) {
  ModelState s = MakeModelState({0, 0, 0.02}, 0);
  s.v_W = Eigen::Vector3d(0.3, 0, -2.5);
  s.rpy_dot = Eigen::Vector3d(0.1, 0, 0);
  EXPECT_DOUBLE_EQ(StopAtFloor(0.04, s), 2.5);
  EXPECT_DOUBLE_EQ(s.p_W.z(), 0.04);
  EXPECT_EQ(s.v_W, Eigen::Vector3d::Zero());
  EXPECT_EQ(s.rpy_dot, Eigen::Vector3d::Zero());
  ModelState up = MakeModelState({0, 0, 1.0}, 0);
  EXPECT_DOUBLE_EQ(StopAtFloor(0.04, up), 0.0);
  EXPECT_DOUBLE_EQ(up.p_W.z(), 1.0);
}

TEST(Dynamics, NamesRoundTripAndAnUnknownOneIsAnError) {
  for (Dynamics d : {Dynamics::Bullet, Dynamics::Nonlinear, Dynamics::Linear})
    EXPECT_EQ(DynamicsFromName(DynamicsName(d)), d);
  try {
    DynamicsFromName("rk4");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "unknown dynamics 'rk4' (bullet, nonlinear, linear)");
  }
}

}  // namespace
}  // namespace raven::vehicles
