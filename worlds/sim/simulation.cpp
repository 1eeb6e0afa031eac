// The accessors of simulation.h. The simulation itself is in files named by
// pipeline stage: compile.cpp (the world from the spec), step.cpp (one step
// as a sequence of stages: control.cpp, failures.cpp, rotors.cpp,
// crashes.cpp, separations.cpp) and outputs.cpp (the run loop and its files).
#include "worlds/sim/simulation.h"

#include "worlds/sim/internal/vehicle.h"

namespace raven::worlds {

Simulation::~Simulation() = default;

double Simulation::time_s() const { return step_ * spec_.dt_s; }

const vehicles::Vec4& Simulation::rotor_command(int i) const { return vehicles_.at(i)->state.command_N; }
void Simulation::inject_force(int i, const Eigen::Vector3d& f_B) {
  vehicles_.at(i)->state.injected_force_B = f_B;
  vehicles_.at(i)->state.force_injected = true;
}
vehicles::InnerLoopState* Simulation::mutable_inner_state(int i) {
  if (!vehicles_.at(i)->model.loop) return nullptr;
  vehicles_[i]->state.law_exposed = true;  // it may change at any time from now: the watchdog checks it every step
  return &vehicles_[i]->state.loop;
}
engine::BodyState Simulation::vehicle_state(int i) const { return vehicles_.at(i)->body_state(); }
const vehicles::RotorSetState& Simulation::rotor_state(int i) const { return vehicles_.at(i)->state.rotors; }
const std::vector<TraceSample>& Simulation::trace(int i) const { return vehicles_.at(i)->state.trace; }
const vehicles::InnerLoopState* Simulation::inner_state(int i) const {
  return vehicles_.at(i)->model.loop ? &vehicles_.at(i)->state.loop : nullptr;
}
const vehicles::InnerLoopModel* Simulation::inner_model(int i) const { return vehicles_.at(i)->model.loop.get(); }
bool Simulation::crashed(int i) const { return vehicles_.at(i)->state.crashed; }
bool Simulation::down(int i) const { return vehicles_.at(i)->state.down; }
bool Simulation::degraded(int i) const { return vehicles_.at(i)->state.health.degraded; }
bool Simulation::retired(int i) const {
  return i >= 0 && static_cast<size_t>(i) < formation_.mission.retired.size() && formation_.mission.retired[i] != 0;
}
Eigen::Vector3d Simulation::command(int i) const { return vehicles_.at(i)->state.cmd.head<3>(); }
double Simulation::health_estimate(int i) const {
  const Vehicle& v = *vehicles_.at(i);
  return v.model.loop ? vehicles::CollectiveHealthEstimate(*v.model.loop, v.state.loop) : 1.0;
}
Eigen::Vector4d Simulation::control_input(int i) const {
  const Vehicle& v = *vehicles_.at(i);
  return vehicles::Unmix(v.model.rotors, v.state.command_N);
}

}  // namespace raven::worlds
