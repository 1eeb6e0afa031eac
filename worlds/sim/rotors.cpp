// Rotors: prop-wash between vehicles, then for each vehicle the delay line,
// the onboard rate damping, the rotor dynamics and the wrench on its body.
#include "worlds/sim/internal/vehicle.h"

namespace raven::worlds {

// Each rotor's thrust factor in the wakes of the other vehicles' rotors.
void Simulation::apply_propwash() {
  if (!spec_.propwash.enabled || vehicles_.size() < 2) return;
  std::vector<vehicles::RotorDisk> disks;
  disks.reserve(4 * vehicles_.size());
  for (size_t i = 0; i < vehicles_.size(); ++i) {
    const Vehicle& v = *vehicles_[i];
    const engine::BodyState s = world_.state(v.body);
    const Eigen::Matrix3d R = s.q_WB.toRotationMatrix();
    const vehicles::Vec4 T = v.rotors.lambda.cwiseProduct(v.rotors.thrust_N);
    for (int k = 0; k < 4; ++k)
      disks.push_back(vehicles::RotorDisk{s.p_WB + R * v.model.p_B[k], R.col(2), T[k],
                                          v.model.params.rotor_radius_m, static_cast<int>(i)});
  }
  const std::vector<double> f = vehicles::ThrustFactors(spec_.propwash, disks);
  for (size_t i = 0; i < vehicles_.size(); ++i)
    for (int k = 0; k < 4; ++k) vehicles_[i]->rotors.wake[k] = f[4 * i + k];
}

// The controller's output reaches the motors `delay` later; a crashed
// vehicle's motors are off at once. The rotors' wrench (and an injected
// force, for one step) acts on the body.
void Simulation::drive_rotors() {
  for (auto& vp : vehicles_) {
    Vehicle& v = *vp;
    v.applied_N = v.delay.push(v.command_N);
    if (v.crashed) v.applied_N.setZero();
    const engine::BodyState s = world_.state(v.body);
    // The onboard rate damping acts on the delayed command, undelayed itself.
    if (!v.crashed) v.applied_N = vehicles::OnboardDamping(v.model, v.applied_N, s.w_WB_B());
    const vehicles::RotorWrench w = vehicles::StepRotors(v.model, v.applied_N, s.w_WB_B(), spec_.dt_s, v.rotors);
    vehicles::ApplyWrench(world_, v.body, w, v.model);
    if (v.force_injected) {
      world_.apply_force_B(v.body, v.injected_force_B, Eigen::Vector3d::Zero());
      v.force_injected = false;
    }
  }
}

}  // namespace raven::worlds
