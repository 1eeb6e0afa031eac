// A fixed-step rigid-body world over Bullet (double precision).
//
// z is up, gravity along -z, SI units. One call to step() advances exactly
// `dt_s` (Bullet's stepSimulation(dt, 0)), so two worlds built from the same
// definitions step bit-identically. Bodies never sleep. Bullet types stay in
// the implementation: callers hold BodyHandles, not pointers.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "engine/shapes.h"

namespace raven::engine {

// Index of a body in its world; valid only for the world that returned it.
struct BodyHandle {
  int id = -1;
  bool valid() const { return id >= 0; }
  bool operator==(const BodyHandle& o) const { return id == o.id; }
};

struct WorldConfig {
  double dt_s = 1e-3;          // physics step [s]
  double gravity_mps2 = 9.81;  // magnitude of gravity along -z [m/s^2]
  double friction = 0.6;       // contact friction coefficient [-]
  double restitution = 0.1;    // contact restitution [-]
};

// A body to add. mass_kg == 0 makes it static (floor, walls, pillar).
struct BodyDef {
  std::string name;
  double mass_kg = 0.0;                                      // [kg]
  Eigen::Vector3d inertia_kgm2 = Eigen::Vector3d::Zero();    // principal, body frame [kg m^2]
  ShapeSpec shape;                                           // collision shape
  Eigen::Vector3d p_WB = Eigen::Vector3d::Zero();            // position [m]
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();  // orientation
  Eigen::Vector3d v_WB_W = Eigen::Vector3d::Zero();          // velocity [m/s]
  Eigen::Vector3d w_WB_W = Eigen::Vector3d::Zero();          // angular velocity [rad/s]
  int group = 1;                                             // collision group bits of this body
  int mask = -1;                                             // groups it collides with (-1: all)
};

// Kinematic state of a body, world frame unless the name says _B.
struct BodyState {
  Eigen::Vector3d p_WB = Eigen::Vector3d::Zero();  // [m]
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();
  Eigen::Vector3d v_WB_W = Eigen::Vector3d::Zero();  // [m/s]
  Eigen::Vector3d w_WB_W = Eigen::Vector3d::Zero();  // [rad/s]
  Eigen::Vector3d w_WB_B() const { return q_WB.conjugate() * w_WB_W; }
};

// A touching pair after a step, with the speed at which they approached.
struct Contact {
  BodyHandle a, b;
  Eigen::Vector3d point_W = Eigen::Vector3d::Zero();  // [m]
  double approach_speed_mps = 0.0;                    // relative normal speed before the step [m/s]
};

class PhysicsWorld {
 public:
  explicit PhysicsWorld(const WorldConfig& config = {});
  ~PhysicsWorld();
  PhysicsWorld(const PhysicsWorld&) = delete;
  PhysicsWorld& operator=(const PhysicsWorld&) = delete;

  BodyHandle add_body(const BodyDef& def);
  int num_bodies() const;
  const std::string& name(BodyHandle b) const;

  // Force f_B applied at point p_B, both in the body frame, relative to the
  // centre of mass. Accumulates until the next step, then is cleared.
  void apply_force_B(BodyHandle b, const Eigen::Vector3d& f_B, const Eigen::Vector3d& p_B);
  // Torque in the body frame; accumulates until the next step.
  void apply_torque_B(BodyHandle b, const Eigen::Vector3d& tau_B);
  // Forces f_B[k] at points p_B[k] (k < n), then the torque tau_B: exactly
  // what n calls of apply_force_B and one of apply_torque_B accumulate, in
  // that order, with one look-up of the body (a vehicle's rotors, each step).
  void apply_wrench_B(BodyHandle b, const Eigen::Vector3d* f_B, const Eigen::Vector3d* p_B, int n,
                      const Eigen::Vector3d& tau_B);

  // Advances exactly one dt. Contacts of this step are then in contacts().
  void step();

  BodyState state(BodyHandle b) const;
  const std::vector<Contact>& contacts() const;
  double time_s() const;
  long long step_count() const;
  // Steps in which nothing touched, integrated without Bullet's solver
  // (bit for bit as with it; physics_world.cpp).
  long long free_steps() const;
  const WorldConfig& config() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace raven::engine
