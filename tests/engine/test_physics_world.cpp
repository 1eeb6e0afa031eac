// Physics checks against closed forms.
#include "engine/physics_world.h"

#include <array>
#include <cmath>
#include <cstring>

#include <gtest/gtest.h>

#include "engine/log.h"

namespace raven::engine {
namespace {

BodyDef Box(double mass, const Eigen::Vector3d& p) {
  BodyDef d;
  d.name = "box";
  d.mass_kg = mass;
  d.inertia_kgm2 = Eigen::Vector3d(0.005, 0.006, 0.009);
  d.shape = ShapeSpec::Box(Eigen::Vector3d(0.3, 0.3, 0.1));
  d.p_WB = p;
  return d;
}

TEST(PhysicsWorld, FreeFallMatchesClosedForm) {
  PhysicsWorld w(WorldConfig{1e-3, 9.81});
  const BodyHandle b = w.add_body(Box(0.5, {0, 0, 100}));
  for (int k = 0; k < 2000; ++k) w.step();
  const double t = w.time_s();
  EXPECT_DOUBLE_EQ(t, 2.0);
  // Semi-implicit Euler differs from z0 - g t^2 / 2 by g dt t / 2.
  const double z_exact = 100 - 0.5 * 9.81 * t * t;
  EXPECT_NEAR(w.state(b).p_WB.z(), z_exact, 0.5 * 9.81 * 1e-3 * t + 1e-9);
  EXPECT_NEAR(w.state(b).v_WB_W.z(), -9.81 * t, 1e-9);
  EXPECT_NEAR(w.state(b).p_WB.x(), 0.0, 1e-12);
}

TEST(PhysicsWorld, HoverForceHoldsAltitude) {
  PhysicsWorld w(WorldConfig{1e-3, 9.81});
  const BodyHandle b = w.add_body(Box(0.5, {0, 0, 1}));
  // Four forces at body points whose moments cancel, summing to m g.
  const double f = 0.5 * 9.81 / 4;
  for (int k = 0; k < 10000; ++k) {
    for (const Eigen::Vector3d& p : {Eigen::Vector3d(0.2, 0, 0), Eigen::Vector3d(-0.2, 0, 0),
                                     Eigen::Vector3d(0, 0.2, 0), Eigen::Vector3d(0, -0.2, 0)})
      w.apply_force_B(b, Eigen::Vector3d(0, 0, f), p);
    w.step();
  }
  EXPECT_NEAR(w.state(b).p_WB.z(), 1.0, 1e-3);
  EXPECT_LT(w.state(b).w_WB_W.norm(), 1e-9);
}

TEST(PhysicsWorld, ForcesAreClearedAfterEachStep) {
  PhysicsWorld w(WorldConfig{1e-3, 0.0});
  const BodyHandle b = w.add_body(Box(1.0, {0, 0, 1}));
  w.apply_force_B(b, Eigen::Vector3d(1, 0, 0), Eigen::Vector3d::Zero());
  w.step();
  const double v1 = w.state(b).v_WB_W.x();
  EXPECT_NEAR(v1, 1e-3, 1e-12);  // a = F/m for one step
  w.step();
  EXPECT_NEAR(w.state(b).v_WB_W.x(), v1, 1e-15);
}

TEST(PhysicsWorld, BodyFrameForceIsRotated) {
  PhysicsWorld w(WorldConfig{1e-3, 0.0});
  BodyDef d = Box(1.0, {0, 0, 1});
  d.q_WB = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  const BodyHandle b = w.add_body(d);
  w.apply_force_B(b, Eigen::Vector3d(1, 0, 0), Eigen::Vector3d::Zero());  // body x = world y
  w.step();
  EXPECT_NEAR(w.state(b).v_WB_W.y(), 1e-3, 1e-12);
  EXPECT_NEAR(w.state(b).v_WB_W.x(), 0.0, 1e-12);
}

// apply_wrench_B accumulates exactly what the single calls do, in their
// order: two worlds, one driven each way, step bit for bit alike (a tilted
// spinning body, thrusts at four hubs, zeros and signed zeros among them).
TEST(PhysicsWorld, WrenchInOneCallMatchesTheSingleCallsBitForBit) {
  const std::array<Eigen::Vector3d, 4> p_B = {Eigen::Vector3d(0.2, 0, 0.01), Eigen::Vector3d(0, 0.2, 0.01),
                                              Eigen::Vector3d(-0.2, 0, 0.01), Eigen::Vector3d(0, -0.2, 0.01)};
  auto make = [](PhysicsWorld& w) {
    BodyDef d = Box(0.5, {0.3, -0.2, 1.0});
    d.q_WB = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()));
    d.w_WB_W = Eigen::Vector3d(0.4, -0.7, 1.1);
    return w.add_body(d);
  };
  PhysicsWorld a, b;
  const BodyHandle ha = make(a), hb = make(b);
  for (int k = 0; k < 300; ++k) {
    std::array<Eigen::Vector3d, 4> f;
    for (int i = 0; i < 4; ++i) f[i] = Eigen::Vector3d(0, k % 7 == 0 ? -0.0 : 0.0, (k % 5 == i) ? 0.0 : 1.2 + 0.1 * i);
    const Eigen::Vector3d tau(0.001 * (k % 3), -0.002, 0.003 * std::sin(k));
    for (int i = 0; i < 4; ++i) a.apply_force_B(ha, f[i], p_B[i]);
    a.apply_torque_B(ha, tau);
    b.apply_wrench_B(hb, f.data(), p_B.data(), 4, tau);
    a.step();
    b.step();
    const BodyState sa = a.state(ha), sb = b.state(hb);
    ASSERT_EQ(0, std::memcmp(sa.p_WB.data(), sb.p_WB.data(), sizeof(double) * 3)) << "step " << k;
    ASSERT_EQ(0, std::memcmp(sa.q_WB.coeffs().data(), sb.q_WB.coeffs().data(), sizeof(double) * 4)) << "step " << k;
    ASSERT_EQ(0, std::memcmp(sa.v_WB_W.data(), sb.v_WB_W.data(), sizeof(double) * 3)) << "step " << k;
    ASSERT_EQ(0, std::memcmp(sa.w_WB_W.data(), sb.w_WB_W.data(), sizeof(double) * 3)) << "step " << k;
  }
  EXPECT_GT((a.state(ha).p_WB - Eigen::Vector3d(0.3, -0.2, 1.0)).norm(), 0.01) << "the wrench moved the body";
}

TEST(PhysicsWorld, TorqueFreeSpinKeepsAngularMomentum) {
  PhysicsWorld w(WorldConfig{1e-3, 0.0});
  BodyDef d = Box(0.5, {0, 0, 5});
  d.w_WB_W = Eigen::Vector3d(0.3, 2.0, 0.5);  // near the intermediate axis: a hard case
  const BodyHandle b = w.add_body(d);
  auto momentum = [&]() {
    const BodyState s = w.state(b);
    const Eigen::Matrix3d R = s.q_WB.toRotationMatrix();
    return Eigen::Vector3d(R * d.inertia_kgm2.asDiagonal() * R.transpose() * s.w_WB_W);
  };
  const Eigen::Vector3d L0 = momentum();
  for (int k = 0; k < 10000; ++k) w.step();
  EXPECT_LT((momentum() - L0).norm() / L0.norm(), 0.01);
}

TEST(PhysicsWorld, BodiesNeverSleep) {
  PhysicsWorld w(WorldConfig{1e-3, 0.0});
  const BodyHandle b = w.add_body(Box(1.0, {0, 0, 1}));
  for (int k = 0; k < 5000; ++k) w.step();  // 5 s at rest: Bullet would deactivate it
  w.apply_force_B(b, Eigen::Vector3d(0, 0, 1), Eigen::Vector3d::Zero());
  w.step();
  EXPECT_GT(w.state(b).v_WB_W.z(), 0.0);
}

TEST(PhysicsWorld, FloorContactIsReportedWithApproachSpeed) {
  PhysicsWorld w(WorldConfig{1e-3, 9.81});
  BodyDef floor;
  floor.name = "floor";
  floor.shape = ShapeSpec::Plane(Eigen::Vector3d::UnitZ(), 0.0);
  const BodyHandle f = w.add_body(floor);
  const BodyHandle b = w.add_body(Box(0.5, {0, 0, 1.25}));  // falls 1.2 m: lands at ~4.85 m/s
  double speed = 0.0;
  for (int k = 0; k < 1000 && speed == 0.0; ++k) {
    w.step();
    for (const Contact& c : w.contacts())
      if ((c.a == b && c.b == f) || (c.a == f && c.b == b)) speed = c.approach_speed_mps;
  }
  EXPECT_NEAR(speed, std::sqrt(2 * 9.81 * 1.2), 0.15);
  for (int k = 0; k < 2000; ++k) w.step();
  EXPECT_NEAR(w.state(b).p_WB.z(), 0.05, 0.01);  // resting on the floor, not through it
}

std::string RunHash() {
  PhysicsWorld w(WorldConfig{1e-3, 9.81});
  BodyDef floor;
  floor.shape = ShapeSpec::Plane(Eigen::Vector3d::UnitZ(), 0.0);
  w.add_body(floor);
  std::vector<BodyHandle> bs;
  for (int i = 0; i < 4; ++i) {
    BodyDef d = Box(0.5, {0.1 * i, 0.05 * i, 0.5 + 0.3 * i});
    d.w_WB_W = Eigen::Vector3d(0.1 * i, -0.2, 0.3);
    bs.push_back(w.add_body(d));
  }
  for (int k = 0; k < 3000; ++k) {
    for (const BodyHandle& b : bs) w.apply_force_B(b, Eigen::Vector3d(0.1, 0, 2.0), Eigen::Vector3d(0.1, 0, 0));
    w.step();
  }
  StateHasher h;
  for (const BodyHandle& b : bs) {
    const BodyState s = w.state(b);
    h.add_all(s.p_WB);
    h.add_all(s.q_WB.coeffs());
    h.add_all(s.v_WB_W);
    h.add_all(s.w_WB_W);
  }
  return h.hex();
}

TEST(PhysicsWorld, TwoWorldsWithContactsStepBitIdentically) { EXPECT_EQ(RunHash(), RunHash()); }

}  // namespace
}  // namespace raven::engine
