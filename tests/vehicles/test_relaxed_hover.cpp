// The relaxed-hover solver (vehicles/relaxed_hover.h): its two-rotor
// solution is TwoRotorSpinRate's spin, each solution is an equilibrium of
// Raven's own rigid body (Bullet, with the rotors' and the aerodynamic
// wrench applied as the simulation applies them), and the infeasible cases
// say why.
#include <cmath>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "engine/physics_world.h"
#include "vehicles/quadrotor.h"
#include "vehicles/relaxed_hover.h"

namespace raven::vehicles {
namespace {

constexpr double kG = 9.81;
const std::array<bool, 4> kRotor1{true, false, false, false};

RotorSetModel Draganflyer(double tw) {
  QuadrotorParams p;
  p.thrust_to_weight = tw;
  return RotorSetModel::FromParams(p, kG);
}

TEST(RelaxedHover, TwoRotorSpinIsTwoRotorSpinRate) {
  const RotorSetModel m = Draganflyer(2.5);
  AeroCoefficients c = PresetAero(m.params, kG);
  // TwoRotorSpinRate takes m g / 2 on each rotor, without the translational
  // lift the spin itself makes: with that term off the problems are the same.
  AeroCoefficients no_lift = c;
  no_lift.translational_lift = 0.0;
  const RelaxedHover h0 = SolveRelaxedHover(m, &no_lift, kRotor1, 0.0);
  ASSERT_TRUE(h0.feasible) << h0.why;
  EXPECT_NEAR(h0.w_B.z(), TwoRotorSpinRate(m, no_lift, 1), 1e-6);
  EXPECT_NEAR(h0.thrust_N[1], m.params.mass_kg * kG / 2, 1e-9);
  // With it, the rotors need a little less and the spin is a little slower.
  const RelaxedHover h = SolveRelaxedHover(m, &c, kRotor1, 0.0);
  ASSERT_TRUE(h.feasible) << h.why;
  EXPECT_NEAR(h.w_B.z() / TwoRotorSpinRate(m, c, 1), 1.0, 0.02);
  EXPECT_LT(h.thrust_N[1], m.params.mass_kg * kG / 2);
  EXPECT_EQ(h.thrust_N[0], 0.0);
  EXPECT_EQ(h.thrust_N[2], 0.0);
  EXPECT_NEAR(h.thrust_N[1], h.thrust_N[3], 1e-12);
  EXPECT_LT(h.tilt_rad, 1e-9);
  EXPECT_LT(h.residual, 1e-9);
}

// The equilibrium flown open loop on Raven's rigid body for `steps` ms;
// the largest deviation of the body rates from it [rad/s].
double FlyOpenLoop(const RotorSetModel& m, const AeroCoefficients& c, const RelaxedHover& h, int steps) {
  engine::PhysicsWorld world;
  const Eigen::Quaterniond q = Eigen::Quaterniond::FromTwoVectors(h.n_B, Eigen::Vector3d::UnitZ());
  engine::BodyDef bd = MakeBodyDef(m.params, "q", Eigen::Vector3d(0, 0, 50), 0.0);
  bd.q_WB = q;
  bd.w_WB_W = q * h.w_B;
  // At rest: the solution takes the air at rest but for the spin (the
  // centre of mass's circle would add its speed at the hubs).
  RotorSetState s = SteadyRotors(m, h.thrust_N);
  const engine::BodyHandle b = world.add_body(bd);
  double worst = 0.0;
  for (int k = 0; k < steps; ++k) {
    const engine::BodyState st = world.state(b);
    const RotorWrench w = StepRotors(m, h.thrust_N, st.w_WB_B(), 1e-3, s);
    ApplyWrench(world, b, w, m);
    const AeroWrench a = Aerodynamics(m, c, s, st.q_WB.conjugate() * st.v_WB_W, st.w_WB_B());
    world.apply_force_B(b, a.f_B, Eigen::Vector3d::Zero());
    world.apply_torque_B(b, a.tau_B);
    world.step();
    worst = std::max(worst, (world.state(b).w_WB_B() - h.w_B).norm());
  }
  const engine::BodyState end = world.state(b);
  EXPECT_LT((end.q_WB * h.n_B - Eigen::Vector3d::UnitZ()).norm(), 0.01) << "the spin axis leaves the vertical";
  EXPECT_LT(std::abs(end.v_WB_W.z()), 0.02) << "the weight is not carried";
  return worst;
}

TEST(RelaxedHover, TwoRotorSolutionIsAFixedPointOfTheRigidBody) {
  const RotorSetModel m = Draganflyer(2.5);
  const AeroCoefficients c = PresetAero(m.params, kG);
  const RelaxedHover h = SolveRelaxedHover(m, &c, kRotor1, 0.0);
  ASSERT_TRUE(h.feasible) << h.why;
  // A second open loop: the rates stay within 1% of the spin.
  EXPECT_LT(FlyOpenLoop(m, c, h, 1000), 0.01 * h.w_B.norm());
}

TEST(RelaxedHover, ThreeRotorSolutionIsAFixedPointOfTheRigidBody) {
  const RotorSetModel m = Draganflyer(2.5);
  const AeroCoefficients c = PresetAero(m.params, kG);
  const RelaxedHover h = SolveRelaxedHover(m, &c, kRotor1, 0.02);
  ASSERT_TRUE(h.feasible) << h.why;
  EXPECT_GT(h.tilt_rad, 0.05);  // tilted: the opposite rotor's moment is carried by the spin
  EXPECT_GT(h.thrust_N[2], 0.0);
  // Tilted, the centre of mass starts the circle from rest, which moves the
  // rotors through the air: a derivative check, over 20 ms, where the rates'
  // mean change is a thousandth of the gyroscopic scale |w|^2 they balance.
  const double drift = FlyOpenLoop(m, c, h, 20);
  EXPECT_LT(drift / 0.02, 1e-3 * h.w_B.squaredNorm());
  // Against a state off the equilibrium (the rates 10% off), it is a derivative check that discriminates.
  RelaxedHover off = h;
  off.w_B *= 1.1;
  EXPECT_GT(FlyOpenLoop(m, c, off, 20) / 0.02, 1e-2 * h.w_B.squaredNorm());
}

// The draganflyer's three-rotor family: the tilt grows fast with the
// opposite rotor's share, past 60 degrees before a quarter of the
// neighbours' thrust, and the neighbours' thrust with it; the two-rotor
// solution has the most margin, 1.4% at T/W 2.0 (vehicles/PHYSICS.md).
TEST(RelaxedHover, DraganflyerThreeRotorFamilyTiltsFastAndTwoRotorsHaveTheMargin) {
  for (double tw : {2.0, 2.5}) {
    const RotorSetModel m = Draganflyer(tw);
    const AeroCoefficients c = PresetAero(m.params, kG);
    const RelaxedHover quarter = SolveRelaxedHover(m, &c, kRotor1, 0.25, M_PI);
    EXPECT_LT(quarter.residual, 1e-9);
    EXPECT_GT(quarter.tilt_rad, 60.0 * M_PI / 180.0);
    EXPECT_FALSE(SolveRelaxedHover(m, &c, kRotor1, 0.25).feasible);
    const RelaxedHover two = SolveRelaxedHover(m, &c, kRotor1, 0.0);
    ASSERT_TRUE(two.feasible) << two.why;
    const RelaxedHover best = BestRelaxedHover(m, &c, kRotor1);
    ASSERT_TRUE(best.feasible);
    EXPECT_EQ(best.rho, 0.0);
    EXPECT_NEAR(two.margin, 1.0 - two.thrust_N[1] / m.max_thrust_N, 1e-12);
  }
  const RelaxedHover at2 = SolveRelaxedHover(Draganflyer(2.0), nullptr, kRotor1, 0.0);
  EXPECT_FALSE(at2.feasible);
  EXPECT_NE(at2.why.find("no aerodynamics"), std::string::npos) << at2.why;
}

TEST(RelaxedHover, InfeasibleCasesSayWhy) {
  const RotorSetModel m = Draganflyer(1.5);  // T_max 0.375 m g: two rotors cannot carry it
  const AeroCoefficients c = PresetAero(m.params, kG);
  const RelaxedHover weak = SolveRelaxedHover(m, &c, kRotor1, 0.0);
  EXPECT_FALSE(weak.feasible);
  EXPECT_NE(weak.why.find("beyond T_max"), std::string::npos) << weak.why;
  const RelaxedHover adjacent = SolveRelaxedHover(m, &c, {true, true, false, false}, 0.0);
  EXPECT_FALSE(adjacent.feasible);
  EXPECT_FALSE(adjacent.why.empty());
  const RelaxedHover pair = SolveRelaxedHover(Draganflyer(2.5), &c, {false, true, false, true}, 0.5);
  EXPECT_TRUE(pair.feasible) << pair.why;  // rotors 1 and 3 carry it; rho does not apply
  EXPECT_EQ(pair.rho, 0.0);
  EXPECT_GT(pair.w_B.z(), 0.0);  // the clockwise pair turns the body counter-clockwise
}

}  // namespace
}  // namespace raven::vehicles
