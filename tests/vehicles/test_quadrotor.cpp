// The quadrotor on the physics world: hover, failures, parameters.
#include "vehicles/quadrotor.h"

#include <gtest/gtest.h>

namespace raven::vehicles {
namespace {

TEST(Quadrotor, HoverThrustEqualToWeightHoldsAltitude) {
  engine::PhysicsWorld w(engine::WorldConfig{1e-3, 9.81});
  const QuadrotorParams p;
  const RotorSetModel m = RotorSetModel::FromParams(p, 9.81);
  const engine::BodyHandle b = w.add_body(MakeBodyDef(p, "q", {0, 0, 1}, 0.3));
  const Vec4 hover = Vec4::Constant(p.mass_kg * 9.81 / 4);
  RotorSetState s = SteadyRotors(m, hover);
  for (int k = 0; k < 10000; ++k) {
    ApplyWrench(w, b, StepRotors(m, hover, w.state(b).w_WB_B(), 1e-3, s), m);
    w.step();
  }
  EXPECT_NEAR(w.state(b).p_WB.z(), 1.0, 1e-3);
  EXPECT_LT(w.state(b).w_WB_W.norm(), 1e-9);
}

TEST(Quadrotor, WeakRotorOnPlusXPitchesTheVehicleUp) {
  engine::PhysicsWorld w(engine::WorldConfig{1e-3, 9.81});
  const QuadrotorParams p;
  const RotorSetModel m = RotorSetModel::FromParams(p, 9.81);
  const engine::BodyHandle b = w.add_body(MakeBodyDef(p, "q", {0, 0, 1}, 0.0));
  const Vec4 hover = Vec4::Constant(p.mass_kg * 9.81 / 4);
  RotorSetState s = SteadyRotors(m, hover);
  std::vector<FailureSpec> f{FailureSpec{0, 0, 0.5, 0.0}};
  for (int k = 0; k < 100; ++k) {
    EXPECT_TRUE(ApplyFailures(f, 0, k * 1e-3, s));
    ApplyWrench(w, b, StepRotors(m, hover, w.state(b).w_WB_B(), 1e-3, s), m);
    w.step();
  }
  // Less lift at +x: positive pitch (nose up about +y), x'' = g theta later.
  EXPECT_GT(EulerZYX(w.state(b).q_WB).y(), 0.01);
  // Roll only through the small yaw coupling of the now unequal drag torques.
  EXPECT_LT(std::abs(EulerZYX(w.state(b).q_WB).x()), 0.05 * EulerZYX(w.state(b).q_WB).y());
  EXPECT_LT(w.state(b).p_WB.z(), 1.0);
}

TEST(Failure, OnsetTimeAndCollectiveLoss) {
  RotorSetState s;
  const std::vector<FailureSpec> f{FailureSpec{0, -1, 0.75, 4.0}, FailureSpec{1, 2, 0.5, 1.0}};
  EXPECT_FALSE(ApplyFailures(f, 0, 3.999, s));
  EXPECT_EQ(s.lambda, Vec4::Ones());
  EXPECT_TRUE(ApplyFailures(f, 0, 4.0, s));
  EXPECT_EQ(s.lambda, Vec4::Constant(0.75));
  EXPECT_TRUE(ApplyFailures(f, 1, 2.0, s));
  EXPECT_EQ(s.lambda, Vec4(1, 1, 0.5, 1));
}

TEST(Params, ValidateNamesTheBadField) {
  QuadrotorParams p;
  EXPECT_EQ(Validate(p), "");
  p.mass_kg = -1;
  EXPECT_EQ(Validate(p).rfind("mass:", 0), 0u);
  p = QuadrotorParams{};
  p.thrust_to_weight = 0.9;
  EXPECT_EQ(Validate(p).rfind("thrust_to_weight:", 0), 0u);
  EXPECT_THROW(BuiltinParams("nope"), std::invalid_argument);
  EXPECT_NEAR(BuiltinParams("draganflyer_flight").thrust_to_weight, 4.0 / 3.0, 1e-12);
}

TEST(Params, EulerAnglesRoundTrip) {
  const Eigen::Quaterniond q = Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX());
  const Eigen::Vector3d rpy = EulerZYX(q);
  EXPECT_NEAR(rpy.x(), 0.3, 1e-12);
  EXPECT_NEAR(rpy.y(), -0.2, 1e-12);
  EXPECT_NEAR(rpy.z(), 0.7, 1e-12);
}

}  // namespace
}  // namespace raven::vehicles
