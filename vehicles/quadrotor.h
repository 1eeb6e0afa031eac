// The quadrotor as a body in the physics world, its sensors and the hover
// PD loop (the stand-in controller of `hover_pd` vehicles). Its rotor
// failures are in vehicles/failures.h.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "engine/physics_world.h"
#include "engine/random.h"
#include "vehicles/failures.h"  // FailureSpec, ApplyFailures (they lived here)
#include "vehicles/rotor.h"

namespace raven::vehicles {

// Body definition for the physics world: mass, principal inertia, a
// collision box spanning the rotor tips, the given position and heading.
engine::BodyDef MakeBodyDef(const QuadrotorParams& p, const std::string& name, const Eigen::Vector3d& p_WB,
                            double yaw_rad);
// Collision box of the vehicle (full sides) [m].
engine::ShapeSpec CollisionShape(const QuadrotorParams& p);

// Applies the rotor wrench (body frame) to the body.
void ApplyWrench(engine::PhysicsWorld& world, engine::BodyHandle body, const RotorWrench& w, const RotorSetModel& m);

// Roll, pitch, yaw (ZYX Euler angles) of q_WB [rad].
Eigen::Vector3d EulerZYX(const Eigen::Quaterniond& q_WB);

// What the motion-capture system reports of one vehicle.
struct Measurement {
  double t_s = 0.0;                               // sample time [s]
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  // position [m]
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();  // velocity [m/s]
  Eigen::Vector3d rpy = Eigen::Vector3d::Zero();  // roll, pitch, yaw [rad]
  Eigen::Vector3d w_B = Eigen::Vector3d::Zero();  // body rates [rad/s]
};

struct SensorNoise {
  engine::NoiseConfig position;  // [m]
  engine::NoiseConfig attitude;  // [rad]
  engine::NoiseConfig velocity;  // [m/s]
  engine::NoiseConfig rate;      // [rad/s]
};

Measurement Measure(const engine::BodyState& truth, double t_s, const SensorNoise& noise, engine::RandomStream& rng);

// A cascaded PD hover loop on the linear model (3.2): position error ->
// desired tilt and collective, attitude error -> U2, U3, U4: the stand-in
// controller of `hover_pd` vehicles, not one of the thesis's inner loops.
struct HoverPdGains {
  double kp_xy = 2.0, kd_xy = 2.5;      // [1/s^2], [1/s]
  double kp_z = 6.0, kd_z = 4.0;        // [1/s^2], [1/s]
  double kp_att = 60.0, kd_att = 12.0;  // [1/s^2], [1/s]
  double kp_yaw = 4.0,
         kd_yaw = 2.0;  // [1/s^2], [1/s]; higher gains limit-cycle with 40 ms delay and the rotors' spin-up torque
  double max_tilt_rad = 0.35;  // [rad]
  // The horizontal accelerations made as tilts in the measured heading's
  // frame; false: in the world frame ((3.2) as written).
  bool heading_frame = true;
};

// U = (U1 [N], U2 [N], U3 [N], U4 [N m]) for the target position and yaw.
Vec4 HoverPd(const RotorSetModel& m, const HoverPdGains& k, const Measurement& meas, const Eigen::Vector3d& target_W,
             double target_yaw_rad);

// The hover PD's attitude loop alone: U for setpoints sp = (U1 collective
// [N], roll [rad], pitch [rad], yaw rate [rad/s]), roll and pitch by
// kp_att and kd_att (the onboard attitude stiffness cancelled, as HoverPd
// does), the yaw rate by kd_yaw.
Vec4 AttitudePd(const RotorSetModel& m, const HoverPdGains& k, const Measurement& meas, const Vec4& sp);

}  // namespace raven::vehicles
