// PhysicsWorld runs Bullet's discrete world with its static bodies asleep,
// without motion states, and with two of Bullet's per-step functions
// replaced by their parts whose results Raven uses, and the solver skipped in
// steps where nothing touches (engine/physics_world.cpp).
// That is an optimisation only if every body still moves bit for bit as in
// Bullet's own world as Bullet's documentation builds it: this test flies
// the same scene, with contacts, through both and compares every bit.
#include <btBulletDynamicsCommon.h>
#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "engine/physics_world.h"

namespace raven::engine {
namespace {

constexpr double kDt = 1e-3;
constexpr int kSteps = 4000;
constexpr int kBoxes = 6;

// Box i: where it starts and how it spins, and the force pushing it about.
Eigen::Vector3d Start(int i) { return {0.12 * i - 0.3, 0.07 * i, 0.3 + 0.25 * i}; }
Eigen::Vector3d Spin(int i) { return {0.3 * i, -0.5, 0.2 * i}; }
Eigen::Vector3d Force(int i, int k) { return {0.4 * ((k / 500 + i) % 3 - 1), 0.3, k < 2000 ? 1.0 : 7.0}; }
const Eigen::Vector3d kPoint(0.1, 0.05, 0);
const Eigen::Vector3d kHalf(0.15, 0.15, 0.05);

struct Final {
  std::vector<btVector3> p, v, w;
  std::vector<btQuaternion> q;
  long long free_steps = 0;          // Raven's world: steps integrated without Bullet's solver
  long long free_after_contact = 0;  // of them, after the first step with a contact
};

Final Raven() {
  PhysicsWorld w(WorldConfig{kDt, 9.81});
  BodyDef floor;
  floor.name = "floor";
  floor.shape = ShapeSpec::Plane(Eigen::Vector3d::UnitZ(), 0.0);
  floor.mask = 2;  // as worlds/sim/compile.cpp: static bodies meet moving ones only
  w.add_body(floor);
  BodyDef wall;
  wall.name = "wall";
  wall.shape = ShapeSpec::Box(Eigen::Vector3d(0.2, 4.0, 2.0));
  wall.p_WB = Eigen::Vector3d(0.6, 0, 1.0);
  wall.mask = 2;
  w.add_body(wall);
  std::vector<BodyHandle> b;
  for (int i = 0; i < kBoxes; ++i) {
    BodyDef d;
    d.name = "box";
    d.mass_kg = 0.5;
    d.inertia_kgm2 = Eigen::Vector3d(0.004, 0.005, 0.008);
    d.shape = ShapeSpec::Box(2 * kHalf);
    d.p_WB = Start(i);
    d.w_WB_W = Spin(i);
    d.group = 2;
    b.push_back(w.add_body(d));
  }
  long long free_at_first_contact = -1;
  for (int k = 0; k < kSteps; ++k) {
    for (int i = 0; i < kBoxes; ++i) w.apply_force_B(b[i], Force(i, k), kPoint);
    w.step();
    if (free_at_first_contact < 0 && !w.contacts().empty()) free_at_first_contact = w.free_steps();
  }
  Final f;
  for (const BodyHandle& h : b) {
    const BodyState s = w.state(h);
    f.p.emplace_back(s.p_WB.x(), s.p_WB.y(), s.p_WB.z());
    f.v.emplace_back(s.v_WB_W.x(), s.v_WB_W.y(), s.v_WB_W.z());
    f.w.emplace_back(s.w_WB_W.x(), s.w_WB_W.y(), s.w_WB_W.z());
    f.q.emplace_back(s.q_WB.x(), s.q_WB.y(), s.q_WB.z(), s.q_WB.w());
  }
  f.free_steps = w.free_steps();
  f.free_after_contact = free_at_first_contact < 0 ? 0 : f.free_steps - free_at_first_contact;
  return f;
}

// The same scene in Bullet's world as its manual sets one up: motion
// states, every body kept awake, every bounding box updated every step.
Final Bullet() {
  btDefaultCollisionConstructionInfo cci;
  cci.m_defaultMaxPersistentManifoldPoolSize = 256;
  cci.m_defaultMaxCollisionAlgorithmPoolSize = 256;
  btDefaultCollisionConfiguration config(cci);
  btCollisionDispatcher dispatcher(&config);
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world(&dispatcher, &broadphase, &solver, &config);
  world.setGravity(btVector3(0, 0, -9.81));
  world.getDispatchInfo().m_deterministicOverlappingPairs = true;
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btMotionState>> states;
  std::vector<std::unique_ptr<btRigidBody>> bodies;
  auto add = [&](double mass, btCollisionShape* shape, const btVector3& p, const btVector3& inertia, int group,
                 int mask) {
    shapes.emplace_back(shape);
    btTransform X;
    X.setIdentity();
    X.setOrigin(p);
    states.push_back(std::make_unique<btDefaultMotionState>(X));
    btRigidBody::btRigidBodyConstructionInfo info(mass, states.back().get(), shape, inertia);
    info.m_friction = 0.6;
    info.m_restitution = 0.1;
    bodies.push_back(std::make_unique<btRigidBody>(info));
    bodies.back()->setActivationState(DISABLE_DEACTIVATION);
    bodies.back()->setUserIndex(static_cast<int>(bodies.size()) - 1);
    world.addRigidBody(bodies.back().get(), group, mask);
    return bodies.back().get();
  };
  // PhysicsWorld's floor: a slab 200 m wide and 2 m deep whose top is z = 0.
  add(0, new btBoxShape(btVector3(100, 100, 1)), btVector3(0, 0, -1), btVector3(0, 0, 0), 1, 2);
  add(0, new btBoxShape(btVector3(0.1, 2.0, 1.0)), btVector3(0.6, 0, 1.0), btVector3(0, 0, 0), 1, 2);
  std::vector<btRigidBody*> b;
  for (int i = 0; i < kBoxes; ++i) {
    const Eigen::Vector3d p = Start(i), s = Spin(i);
    b.push_back(add(0.5, new btBoxShape(btVector3(kHalf.x(), kHalf.y(), kHalf.z())), btVector3(p.x(), p.y(), p.z()),
                    btVector3(0.004, 0.005, 0.008), 2, -1));
    b.back()->setAngularVelocity(btVector3(s.x(), s.y(), s.z()));
  }
  for (int k = 0; k < kSteps; ++k) {
    for (int i = 0; i < kBoxes; ++i) {
      const btMatrix3x3& R = b[i]->getWorldTransform().getBasis();
      const Eigen::Vector3d f = Force(i, k);
      b[i]->applyForce(R * btVector3(f.x(), f.y(), f.z()), R * btVector3(kPoint.x(), kPoint.y(), kPoint.z()));
    }
    world.stepSimulation(kDt, 0);
  }
  Final f;
  for (btRigidBody* r : b) {
    f.p.push_back(r->getWorldTransform().getOrigin());
    f.v.push_back(r->getLinearVelocity());
    f.w.push_back(r->getAngularVelocity());
    f.q.push_back(r->getWorldTransform().getRotation());
  }
  for (auto& r : bodies) world.removeRigidBody(r.get());
  return f;
}

TEST(PhysicsWorldBullet, EveryBodyMovesBitForBitAsInBulletsOwnWorld) {
  const Final a = Raven(), b = Bullet();
  int touching = 0;
  for (int i = 0; i < kBoxes; ++i) {
    for (int j = 0; j < 3; ++j) {
      EXPECT_EQ(a.p[i][j], b.p[i][j]) << "box " << i << " position " << j;
      EXPECT_EQ(a.v[i][j], b.v[i][j]) << "box " << i << " velocity " << j;
      EXPECT_EQ(a.w[i][j], b.w[i][j]) << "box " << i << " angular velocity " << j;
    }
    for (int j = 0; j < 4; ++j) EXPECT_EQ(a.q[i][j], b.q[i][j]) << "box " << i << " attitude " << j;
    touching += a.p[i].z() < 0.2;
  }
  // The scene is worth comparing only if boxes met the floor, the wall and
  // one another: the pushes stack them against the wall, then lift them.
  EXPECT_GT(touching, 0);
  // Both of PhysicsWorld's paths flew: the boxes fall free (spinning, so the
  // gyroscopic term is in it) before they land, then touch to the end.
  EXPECT_GT(a.free_steps, 100);
  EXPECT_LT(a.free_steps, kSteps - 100);
  // And free again after touching (the last pushes lift the boxes off), so
  // whatever Bullet's islands and solver leave behind is flown through too.
  EXPECT_GT(a.free_after_contact, 10);
}

}  // namespace
}  // namespace raven::engine
