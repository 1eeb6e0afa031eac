// Rotors: prop-wash between vehicles, then for each vehicle the delay line,
// the onboard rate damping, the rotor dynamics and the wrench on its body.
#include <algorithm>
#include <cmath>

#include "worlds/sim/internal/vehicle.h"

namespace raven::worlds {

// Each rotor's thrust factor in the wakes of the other vehicles' rotors.
// A vehicle-level broad phase first (vehicles::WakeNeighbours): the rotor
// disks, and the rotor-level model, only for the vehicles some wake may
// reach and their sources; every other factor is exactly 1, as the model
// over all rotors would give it.
void Simulation::apply_propwash() {
  if (!spec_.propwash.enabled || vehicles_.size() < 2) return;
  // Reused from step to step (one set per thread: sweeps fly missions on
  // several), so the step allocates nothing here.
  thread_local std::vector<vehicles::WakeVehicle> hulls;
  thread_local std::vector<char> involved;
  thread_local std::vector<vehicles::RotorDisk> disks;
  thread_local std::vector<double> f;
  hulls.resize(vehicles_.size());
  for (size_t i = 0; i < vehicles_.size(); ++i) {
    const Vehicle& v = *vehicles_[i];
    const engine::BodyState& s = v.body_state();
    const vehicles::Vec4 T = v.state.rotors.lambda.cwiseProduct(v.state.rotors.thrust_N);
    vehicles::WakeVehicle& h = hulls[i];
    h.centre_W = s.p_WB;
    h.axis_W = s.q_WB * Eigen::Vector3d::UnitZ();
    h.hub_offset_m = v.model.hub_offset_m;
    h.rotor_radius_m = v.model.rotors.params.rotor_radius_m;
    h.blows = !(T.array() <= 0.0).all();
  }
  for (auto& v : vehicles_) v->state.rotors.wake.setOnes();
  if (!vehicles::WakeNeighbours(spec_.propwash, hulls, involved)) return;
  disks.clear();
  for (size_t i = 0; i < vehicles_.size(); ++i) {
    if (!involved[i]) continue;
    const Vehicle& v = *vehicles_[i];
    const engine::BodyState& s = v.body_state();
    const Eigen::Matrix3d R = s.q_WB.toRotationMatrix();
    const vehicles::Vec4 T = v.state.rotors.lambda.cwiseProduct(v.state.rotors.thrust_N);
    for (int k = 0; k < 4; ++k)
      disks.push_back(vehicles::RotorDisk{s.p_WB + R * v.model.rotors.p_B[k], R.col(2), T[k],
                                          v.model.rotors.params.rotor_radius_m, static_cast<int>(i)});
  }
  vehicles::ThrustFactors(spec_.propwash, disks, f);
  size_t r = 0;
  for (size_t i = 0; i < vehicles_.size(); ++i)
    if (involved[i])
      for (int k = 0; k < 4; ++k) vehicles_[i]->state.rotors.wake[k] = f[r++];
}

// The controller's output reaches the motors `delay` later; a crashed
// vehicle's motors are off at once. The rotors' wrench (and an injected
// force, for one step) acts on the body.
void Simulation::drive_rotors() {
  for (size_t i = 0; i < vehicles_.size(); ++i) {
    auto& v = vehicles_[i];
    const VehicleModel& m = v->model;
    VehicleState& s = v->state;
    s.applied_N = s.delay.push(s.command_N);
    if (s.crashed) s.applied_N.setZero();
    const engine::BodyState& body = v->body_state();
    const Eigen::Vector3d w_B = body.w_WB_B();
    // The onboard stabilisation (rate damping, attitude stiffness) acts on
    // the delayed command, undelayed itself, from the vehicle's own gyros
    // and attitude. Off once a fault-tolerant loop has taken over: designed
    // about a level hover, it would spend the rotors on fighting the spin.
    if (!s.crashed && !s.loop.ftc_model) {
      double roll = 0.0, pitch = 0.0;
      if (m.rotors.params.onboard_attitude_gain > 0) {
        // vehicles::EulerZYX's roll and pitch, computed as it computes them,
        // without its yaw (an arc tangent nothing here reads).
        const Eigen::Matrix3d R = body.q_WB.toRotationMatrix();
        pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
        roll = std::atan2(R(2, 1), R(2, 2));
      }
      s.applied_N = vehicles::OnboardDamping(m.rotors, s.applied_N, w_B, roll, pitch);
    }
    const vehicles::RotorWrench w = vehicles::StepRotors(m.rotors, s.applied_N, w_B, spec_.dt_s, s.rotors);
    // The wind at the vehicle during this step, and the aerodynamics of the
    // body's motion through it (the rotors' state just stepped).
    const Eigen::Vector3d wind_W = winds_.empty() ? Eigen::Vector3d::Zero() : winds_[i].advance(time_s());
    vehicles::AeroWrench aero;
    if (m.aero)
      aero = vehicles::Aerodynamics(m.rotors, m.aero_c, s.rotors, body.q_WB.conjugate() * (body.v_WB_W - wind_W), w_B);
    if (m.dynamics == vehicles::Dynamics::Bullet) {
      vehicles::ApplyWrench(world_, m.body, w, m.rotors);
      if (s.force_injected) world_.apply_force_B(m.body, s.injected_force_B, Eigen::Vector3d::Zero());
      if (m.aero) {
        world_.apply_force_B(m.body, aero.f_B, Eigen::Vector3d::Zero());
        world_.apply_torque_B(m.body, aero.tau_B);
      }
    } else {
      // The model's step (propagate_models, after the physics step) takes it.
      s.modelled.wrench = vehicles::Resultant(m.rotors, w, m.dynamics == vehicles::Dynamics::Nonlinear);
      s.modelled.extra_force_W =
          s.force_injected ? Eigen::Vector3d(body.q_WB * s.injected_force_B) : Eigen::Vector3d::Zero();
      if (m.aero) {
        s.modelled.extra_force_W += body.q_WB * aero.f_B;
        s.modelled.wrench.tau_B += aero.tau_B;
      }
    }
    s.force_injected = false;
  }
}

// Under nonlinear and linear dynamics each vehicle's state advances by its
// model over the step, with the wrench of drive_rotors() held; the floor
// stops it (vehicles/dynamics.h). Bullet's vehicles moved in world_.step().
// Then every vehicle's body state is read once for the stages that follow.
void Simulation::propagate_models() {
  for (auto& v : vehicles_) {
    const VehicleModel& m = v->model;
    VehicleState& s = v->state;
    if (m.dynamics == vehicles::Dynamics::Bullet) {
      v->read_body(world_);
      continue;
    }
    if (m.dynamics == vehicles::Dynamics::Nonlinear)
      vehicles::StepNonlinear(m.spec->params, spec_.physics.gravity_mps2, s.modelled.wrench, s.modelled.extra_force_W,
                              spec_.dt_s, s.modelled.body);
    else
      vehicles::StepLinear(m.spec->params, spec_.physics.gravity_mps2, s.modelled.wrench, s.modelled.extra_force_W,
                           spec_.dt_s, s.modelled.body, spec_.physics.linear_heading_frame);
    s.modelled.floor_impact_mps = vehicles::StopAtFloor(0.5 * m.spec->params.body_height_m, s.modelled.body);
    v->read_body(world_);
  }
}

}  // namespace raven::worlds
