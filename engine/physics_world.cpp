#include "engine/physics_world.h"

#include <stdexcept>

#include <btBulletDynamicsCommon.h>

namespace raven::engine {
namespace {

btVector3 ToBt(const Eigen::Vector3d& v) { return btVector3(v.x(), v.y(), v.z()); }
Eigen::Vector3d FromBt(const btVector3& v) { return {v.x(), v.y(), v.z()}; }

std::unique_ptr<btCollisionShape> MakeShape(const ShapeSpec& s) {
  switch (s.type) {
    case ShapeType::kBox:
      return std::make_unique<btBoxShape>(ToBt(0.5 * s.size_m));  // Bullet: half extents
    case ShapeType::kCylinder:
      return std::make_unique<btCylinderShapeZ>(btVector3(s.radius_m, s.radius_m, 0.5 * s.height_m));
    case ShapeType::kSphere:
      return std::make_unique<btSphereShape>(s.radius_m);
    case ShapeType::kPlane:
      return std::make_unique<btStaticPlaneShape>(ToBt(s.normal), s.offset_m);
  }
  throw std::logic_error("unknown shape type");
}

// Bullet's discrete world without two pieces of work whose results Raven
// never uses (Bullet 3.24's own functions, less the no-ops; each body's
// trajectory is bit for bit the base class's):
// - createPredictiveContacts predicts every body's next transform for
//   continuous collision detection, which acts only for a body with a CCD
//   motion threshold. Raven sets none (BodyDef has no such field), so all that
//   is left is resetting each body's hit fraction.
// - predictUnconstraintMotion damps each velocity by pow(1 - damping, dt)
//   before predicting the transform. Raven's bodies have no damping, and
//   pow(1, dt) is exactly 1, so a body without damping skips it.
//
// And one shortcut, for the steps in which nothing touches (a mission's usual
// step: vehicles in the air). With no joint, no predictive contact and no
// contact point in any manifold, Bullet's island building and sequential-
// impulse solver have nothing to solve: all they do is integrate each
// body's forces into its velocity (btSequentialImpulseConstraintSolver's
// initSolverBody, convertBodies and writeBackBodies). The shortcut does that
// integration with the same operations in the same order, and skips the
// islands. Their tags are read only by the solver (the next step that has a
// contact builds them afresh); building them also puts islands to sleep and
// wakes bodies touching a kinematic one, which cannot happen when every
// moving body is kept awake (DISABLE_DEACTIVATION) and none is kinematic,
// as NothingToSolve() requires. Counted in free_steps().
class DynamicsWorld final : public btDiscreteDynamicsWorld {
 public:
  using btDiscreteDynamicsWorld::btDiscreteDynamicsWorld;
  long long free_steps = 0;

 protected:
  void calculateSimulationIslands() override {
    free_ = NothingToSolve();
    if (!free_) btDiscreteDynamicsWorld::calculateSimulationIslands();
  }
  void solveConstraints(btContactSolverInfo& info) override {
    if (!free_) {
      btDiscreteDynamicsWorld::solveConstraints(info);
      return;
    }
    ++free_steps;
    const btScalar dt = info.m_timeStep;
    const btVector3 zero(0, 0, 0);  // the solver's velocity change, added as the solver adds it
    for (int i = 0; i < m_nonStaticRigidBodies.size(); ++i) {
      btRigidBody* body = m_nonStaticRigidBodies[i];
      btVector3 impulse = body->getTotalForce() * body->getInvMass() * dt;
      btVector3 turn = body->getTotalTorque() * body->getInvInertiaTensorWorld() * dt;
      if (body->getInvMass()) {
        const int flags = body->getFlags();
        if (flags & BT_ENABLE_GYROSCOPIC_FORCE_EXPLICIT)
          turn -=
              body->computeGyroscopicForceExplicit(info.m_maxGyroscopicForce) * body->getInvInertiaTensorWorld() * dt;
        if (flags & BT_ENABLE_GYROSCOPIC_FORCE_IMPLICIT_WORLD) turn += body->computeGyroscopicImpulseImplicit_World(dt);
        if (flags & BT_ENABLE_GYROSCOPIC_FORCE_IMPLICIT_BODY) turn += body->computeGyroscopicImpulseImplicit_Body(dt);
      }
      body->setLinearVelocity((body->getLinearVelocity() + zero) + impulse);
      body->setAngularVelocity((body->getAngularVelocity() + zero) + turn);
    }
  }

  void createPredictiveContacts(btScalar) override {
    releasePredictiveContacts();
    for (int i = 0; i < m_nonStaticRigidBodies.size(); ++i) m_nonStaticRigidBodies[i]->setHitFraction(1);
  }
  void predictUnconstraintMotion(btScalar dt) override {
    for (int i = 0; i < m_nonStaticRigidBodies.size(); ++i) {
      btRigidBody* body = m_nonStaticRigidBodies[i];
      if (body->isStaticOrKinematicObject()) continue;
      if (body->getLinearDamping() != 0 || body->getAngularDamping() != 0) body->applyDamping(dt);
      body->predictIntegratedTransform(dt, body->getInterpolationWorldTransform());
    }
  }

 private:
  bool free_ = false;
  // Whether the solver would only integrate forces this step. Every moving
  // body must be awake (Raven's never sleep), as the solver skips sleeping
  // islands; a manifold without points gives the solver no row.
  bool NothingToSolve() const {
    if (m_constraints.size() != 0 || m_predictiveManifolds.size() != 0) return false;
    for (int i = 0; i < m_nonStaticRigidBodies.size(); ++i) {
      const btRigidBody* body = m_nonStaticRigidBodies[i];
      if (body->isStaticOrKinematicObject() || body->getActivationState() != DISABLE_DEACTIVATION) return false;
    }
    for (int i = 0; i < m_dispatcher1->getNumManifolds(); ++i)
      if (m_dispatcher1->getManifoldByIndexInternal(i)->getNumContacts() != 0) return false;
    return true;
  }
};

}  // namespace

// Bullet's default pools (4096 manifolds, 4096 algorithms) are allocated and
// cleared for every world, a cost that shows in sweeps of short missions;
// a mission has tens of bodies, and a full pool falls back to the heap.
static btDefaultCollisionConstructionInfo SmallPools() {
  btDefaultCollisionConstructionInfo cci;
  cci.m_defaultMaxPersistentManifoldPoolSize = 256;
  cci.m_defaultMaxCollisionAlgorithmPoolSize = 256;
  return cci;
}

struct PhysicsWorld::Impl {
  WorldConfig config;
  btDefaultCollisionConfiguration collision_config{SmallPools()};
  btCollisionDispatcher dispatcher{&collision_config};
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  DynamicsWorld world{&dispatcher, &broadphase, &solver, &collision_config};
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btRigidBody>> bodies;
  std::vector<std::string> names;
  std::vector<Eigen::Vector3d> v_before;  // velocities at the start of the step
  // Each body's state as state() returns it, read off Bullet once per step
  // (callers read a vehicle's state several times a step; the quaternion
  // from the basis is the costly part). Static bodies never move: read once.
  std::vector<BodyState> states;
  std::vector<int> dynamic_ids;
  std::vector<Contact> contacts;
  long long steps = 0;

  ~Impl() {
    for (auto& b : bodies) world.removeRigidBody(b.get());
  }
  static BodyState Read(const btRigidBody& body) {
    const btTransform& X = body.getWorldTransform();
    const btQuaternion q = X.getRotation();
    BodyState s;
    s.p_WB = FromBt(X.getOrigin());
    s.q_WB = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z());
    s.v_WB_W = FromBt(body.getLinearVelocity());
    s.w_WB_W = FromBt(body.getAngularVelocity());
    return s;
  }
  btRigidBody& body(BodyHandle h) const {
    if (h.id < 0 || h.id >= static_cast<int>(bodies.size()))
      throw std::out_of_range("invalid body handle " + std::to_string(h.id));
    return *bodies[h.id];
  }
};

PhysicsWorld::PhysicsWorld(const WorldConfig& config) : impl_(std::make_unique<Impl>()) {
  impl_->config = config;
  impl_->world.setGravity(btVector3(0, 0, -config.gravity_mps2));  // Bullet's default is -y, 10
  // Order contact pairs so that runs with contacts stay deterministic.
  impl_->world.getDispatchInfo().m_deterministicOverlappingPairs = true;
  impl_->world.setForceUpdateAllAabbs(false);  // static bodies never move (add_body)
}

PhysicsWorld::~PhysicsWorld() = default;

BodyHandle PhysicsWorld::add_body(const BodyDef& def) {
  if (def.mass_kg < 0) throw std::invalid_argument("body '" + def.name + "': negative mass");
  std::unique_ptr<btCollisionShape> shape;
  btTransform X;
  X.setOrigin(ToBt(def.p_WB));
  X.setRotation(btQuaternion(def.q_WB.x(), def.q_WB.y(), def.q_WB.z(), def.q_WB.w()));
  if (def.shape.type == ShapeType::kPlane && def.mass_kg == 0) {
    // A static half-space becomes a slab whose top face is the plane
    // (kSlabHalfWidth m each way, 2 kSlabHalfDepth m deep). An infinite
    // plane's bounding box overlaps every body, so Bullet would run a
    // narrow-phase test against it for each body on every step; a slab's
    // box overlaps only bodies near the surface. Contacts are the same
    // within the slab's extent, which dwarfs any room.
    constexpr double kSlabHalfWidth = 100.0, kSlabHalfDepth = 1.0;
    const Eigen::Vector3d n = def.shape.normal.normalized();
    shape = std::make_unique<btBoxShape>(btVector3(kSlabHalfWidth, kSlabHalfWidth, kSlabHalfDepth));
    const Eigen::Quaterniond q = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), n);
    X.setOrigin(ToBt(n * (def.shape.offset_m / def.shape.normal.norm() - kSlabHalfDepth)));
    X.setRotation(btQuaternion(q.x(), q.y(), q.z(), q.w()));
  } else {
    shape = MakeShape(def.shape);
  }
  // No motion state: Raven reads each body's transform off the body, and a
  // motion state would cost Bullet an interpolated transform per body and step.
  btRigidBody::btRigidBodyConstructionInfo info(def.mass_kg, nullptr, shape.get(), ToBt(def.inertia_kgm2));
  info.m_startWorldTransform = X;
  info.m_friction = impl_->config.friction;
  info.m_restitution = impl_->config.restitution;
  info.m_linearDamping = 0;
  info.m_angularDamping = 0;
  auto body = std::make_unique<btRigidBody>(info);
  if (def.mass_kg > 0) {
    // Sleeping bodies ignore forces, so a moving body never sleeps. A static
    // body is left to Bullet, which puts it to sleep in addRigidBody: its
    // bounding box is then never recomputed (setForceUpdateAllAabbs(false)),
    // where a body kept awake had its box recomputed and re-inserted every
    // step although it never moves. Contacts are unchanged: a pair is tested
    // whenever one of its bodies is awake.
    body->setActivationState(DISABLE_DEACTIVATION);
    body->setLinearVelocity(ToBt(def.v_WB_W));
    body->setAngularVelocity(ToBt(def.w_WB_W));
  }
  const int id = static_cast<int>(impl_->bodies.size());
  body->setUserIndex(id);
  impl_->world.addRigidBody(body.get(), def.group, def.mask);
  impl_->shapes.push_back(std::move(shape));
  impl_->bodies.push_back(std::move(body));
  impl_->names.push_back(def.name);
  impl_->v_before.emplace_back(Eigen::Vector3d::Zero());
  impl_->states.push_back(Impl::Read(*impl_->bodies.back()));
  if (def.mass_kg > 0) impl_->dynamic_ids.push_back(id);
  return BodyHandle{id};
}

int PhysicsWorld::num_bodies() const { return static_cast<int>(impl_->bodies.size()); }
const std::string& PhysicsWorld::name(BodyHandle b) const {
  impl_->body(b);
  return impl_->names[b.id];
}

void PhysicsWorld::apply_force_B(BodyHandle b, const Eigen::Vector3d& f_B, const Eigen::Vector3d& p_B) {
  btRigidBody& body = impl_->body(b);
  const btMatrix3x3& R = body.getWorldTransform().getBasis();
  // Bullet wants both vectors in the world frame, relative to the COM.
  body.applyForce(R * ToBt(f_B), R * ToBt(p_B));
}

void PhysicsWorld::apply_torque_B(BodyHandle b, const Eigen::Vector3d& tau_B) {
  btRigidBody& body = impl_->body(b);
  body.applyTorque(body.getWorldTransform().getBasis() * ToBt(tau_B));
}

void PhysicsWorld::apply_wrench_B(BodyHandle b, const Eigen::Vector3d* f_B, const Eigen::Vector3d* p_B, int n,
                                  const Eigen::Vector3d& tau_B) {
  btRigidBody& body = impl_->body(b);
  const btMatrix3x3& R = body.getWorldTransform().getBasis();
  for (int k = 0; k < n; ++k) body.applyForce(R * ToBt(f_B[k]), R * ToBt(p_B[k]));
  body.applyTorque(R * ToBt(tau_B));
}

void PhysicsWorld::step() {
  for (size_t i = 0; i < impl_->bodies.size(); ++i) impl_->v_before[i] = FromBt(impl_->bodies[i]->getLinearVelocity());
  impl_->world.stepSimulation(impl_->config.dt_s, 0);  // exactly one step of dt
  ++impl_->steps;
  for (const int id : impl_->dynamic_ids) impl_->states[id] = Impl::Read(*impl_->bodies[id]);

  // Touching pairs, with the normal speed at which they approached.
  impl_->contacts.clear();
  const int n = impl_->dispatcher.getNumManifolds();
  for (int i = 0; i < n; ++i) {
    const btPersistentManifold* m = impl_->dispatcher.getManifoldByIndexInternal(i);
    const int a = m->getBody0()->getUserIndex();
    const int b = m->getBody1()->getUserIndex();
    for (int k = 0; k < m->getNumContacts(); ++k) {
      // Bullet keeps points within its contact threshold (a few cm) and its
      // solver starts braking there, so the approach speed is read from the
      // velocities before the first step that has the point.
      const btManifoldPoint& pt = m->getContactPoint(k);
      const Eigen::Vector3d nrm = FromBt(pt.m_normalWorldOnB);
      const double speed = std::abs((impl_->v_before[a] - impl_->v_before[b]).dot(nrm));
      impl_->contacts.push_back(Contact{BodyHandle{a}, BodyHandle{b}, FromBt(pt.getPositionWorldOnB()), speed});
      break;  // one record per touching pair
    }
  }
}

BodyState PhysicsWorld::state(BodyHandle b) const {
  impl_->body(b);  // throws for an invalid handle
  return impl_->states[b.id];
}

const std::vector<Contact>& PhysicsWorld::contacts() const { return impl_->contacts; }
double PhysicsWorld::time_s() const { return impl_->steps * impl_->config.dt_s; }
long long PhysicsWorld::step_count() const { return impl_->steps; }
long long PhysicsWorld::free_steps() const { return impl_->world.free_steps; }
const WorldConfig& PhysicsWorld::config() const { return impl_->config; }

}  // namespace raven::engine
