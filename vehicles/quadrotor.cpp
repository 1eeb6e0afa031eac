#include "vehicles/quadrotor.h"

#include <algorithm>

namespace raven::vehicles {

engine::ShapeSpec CollisionShape(const QuadrotorParams& p) {
  const double span = 2.0 * p.half_span_m();
  return engine::ShapeSpec::Box(Eigen::Vector3d(span, span, p.body_height_m));
}

engine::BodyDef MakeBodyDef(const QuadrotorParams& p, const std::string& name, const Eigen::Vector3d& p_WB,
                            double yaw_rad) {
  engine::BodyDef d;
  d.name = name;
  d.mass_kg = p.mass_kg;
  d.inertia_kgm2 = Eigen::Vector3d(p.Ixx_kgm2, p.Iyy_kgm2, p.Izz_kgm2);
  d.shape = CollisionShape(p);
  d.p_WB = p_WB;
  d.q_WB = Eigen::Quaterniond(Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()));
  return d;
}

void ApplyWrench(engine::PhysicsWorld& world, engine::BodyHandle body, const RotorWrench& w, const RotorSetModel& m) {
  world.apply_wrench_B(body, w.f_B.data(), m.p_B.data(), 4, w.tau_B);
}

Eigen::Vector3d EulerZYX(const Eigen::Quaterniond& q) {
  const Eigen::Matrix3d R = q.toRotationMatrix();
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  return {roll, pitch, yaw};
}

Measurement Measure(const engine::BodyState& truth, double t_s, const SensorNoise& noise, engine::RandomStream& rng) {
  Measurement m;
  m.t_s = t_s;
  m.p_W = engine::Corrupt(truth.p_WB, noise.position, rng);
  m.rpy = engine::Corrupt(EulerZYX(truth.q_WB), noise.attitude, rng);
  m.v_W = engine::Corrupt(truth.v_WB_W, noise.velocity, rng);
  m.w_B = engine::Corrupt(truth.w_WB_B(), noise.rate, rng);
  return m;
}

Vec4 HoverPd(const RotorSetModel& m, const HoverPdGains& k, const Measurement& s, const Eigen::Vector3d& target_W,
             double target_yaw) {
  const QuadrotorParams& p = m.params;
  const Eigen::Vector3d e = target_W - s.p_W;
  const double ax = k.kp_xy * e.x() - k.kd_xy * s.v_W.x();
  const double ay = k.kp_xy * e.y() - k.kd_xy * s.v_W.y();
  const double az = k.kp_z * e.z() - k.kd_z * s.v_W.z();
  // (3.2): x'' = g theta, y'' = -g phi, in the heading frame (or the world's).
  const double cy = k.heading_frame ? std::cos(s.rpy.z()) : 1.0, sy = k.heading_frame ? std::sin(s.rpy.z()) : 0.0;
  const double ax_h = cy * ax + sy * ay, ay_h = -sy * ax + cy * ay;
  const double pitch_d = std::clamp(ax_h / m.g_mps2, -k.max_tilt_rad, k.max_tilt_rad);
  const double roll_d = std::clamp(-ay_h / m.g_mps2, -k.max_tilt_rad, k.max_tilt_rad);
  const double tilt = std::max(0.5, std::cos(s.rpy.x()) * std::cos(s.rpy.y()));
  const double U1 = p.mass_kg * (m.g_mps2 + az) / tilt;
  const double U2 = p.Ixx_kgm2 / p.arm_m * (k.kp_att * (roll_d - s.rpy.x()) - k.kd_att * s.w_B.x());
  const double U3 = p.Iyy_kgm2 / p.arm_m * (k.kp_att * (pitch_d - s.rpy.y()) - k.kd_att * s.w_B.y());
  // The stand-in was designed without the onboard attitude stiffness
  // (QuadrotorParams::onboard_attitude_gain): it cancels it from its own
  // attitude measurement, so that it flies as before.
  const double ka = p.onboard_attitude_gain;
  const double eyaw = std::remainder(target_yaw - s.rpy.z(), 2.0 * M_PI);
  const double U4 = p.Izz_kgm2 * (k.kp_yaw * eyaw - k.kd_yaw * s.w_B.z());
  return Vec4(U1, U2 + ka * s.rpy.x(), U3 + ka * s.rpy.y(), U4);
}

Vec4 AttitudePd(const RotorSetModel& m, const HoverPdGains& k, const Measurement& s, const Vec4& sp) {
  const QuadrotorParams& p = m.params;
  const double ka = p.onboard_attitude_gain;
  const double U2 = p.Ixx_kgm2 / p.arm_m * (k.kp_att * (sp[1] - s.rpy.x()) - k.kd_att * s.w_B.x());
  const double U3 = p.Iyy_kgm2 / p.arm_m * (k.kp_att * (sp[2] - s.rpy.y()) - k.kd_att * s.w_B.y());
  const double U4 = p.Izz_kgm2 * k.kd_yaw * (sp[3] - s.w_B.z());
  return Vec4(sp[0], U2 + ka * s.rpy.x(), U3 + ka * s.rpy.y(), U4);
}

}  // namespace raven::vehicles
