// A scenario as a step-by-step environment (Gymnasium's reset/step), and n
// copies of it stepped together on several threads. One step of an Env is
// one controller period of the world: the action given is what the flown
// vehicles' controllers output at the controller update that starts the
// step (then held, through the world's loop delay, by the motors); the
// observation is what they will read at the next update, the motion-capture
// measurement with the world's rate, noise and bias (Simulation::
// next_measurement), exactly what a built-in law reads there.
//
// Observation of one flown vehicle, kObservationSize numbers:
//   0-2   position p_W [m], world frame (z up)
//   3-5   velocity v_W [m/s], world frame
//   6-8   roll, pitch, yaw [rad] (Z-Y-X Euler angles of the body to the world)
//   9-11  body rates w_B [rad/s], body frame
//   12-15 the vehicle's command: x, y, z [m], yaw [rad] (its scenario's steps,
//         or the formation's last waypoint)
//   16-17 the command's horizontal velocity [m/s], world frame
// Action of one flown vehicle, 4 numbers at the Env's ActionLevel
// (worlds/sim/simulation.h): rotor thrusts T1-T4 [N]; or U1 [N], U2 [N],
// U3 [N], U4 [N m]; or U1 [N], roll [rad], pitch [rad], yaw rate [rad/s];
// or a setpoint x, y, z [m], yaw [rad]. kBuiltin takes none (the
// scenario's laws fly; the Env observes).
#pragma once

#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "worlds/sim/simulation.h"

namespace raven::worlds {

constexpr int kObservationSize = 18;
constexpr int kActionSize = 4;

// The name of a level ("builtin", "rotor_thrusts", "collective_and_torques",
// "attitude", "position") and back; ParseActionLevel throws std::invalid_argument.
std::string ActionLevelName(ActionLevel level);
ActionLevel ParseActionLevel(const std::string& name);

struct EnvOptions {
  ActionLevel level = ActionLevel::kCollectiveAndTorques;
  std::vector<int> vehicles;  // the vehicles flown, by index (empty: all)
  // What ends an episode (terminated) besides a watchdog fault: a flown
  // vehicle's crash, its coming down (crashed, or resting on the floor), a
  // collision event of one.
  bool end_on_crash = true, end_on_down = true, end_on_collision = false;
};

class Env {
 public:
  // Throws std::out_of_range for a vehicle that does not exist.
  Env(WorldSpec spec, EnvOptions options);
  Env(const Env&) = delete;
  Env& operator=(const Env&) = delete;

  // A fresh run of the world (the scenario's seed, or `seed`).
  void reset(std::optional<uint64_t> seed = std::nullopt);
  // One controller period with `action` (action_size() numbers, the flown
  // vehicles' in order). Throws std::invalid_argument for a wrong size or a
  // non-finite entry (naming it), std::logic_error after the episode ended.
  void step(const double* action, size_t size);
  // The observation (observation_size() numbers) into out.
  void observation(double* out) const;
  // Injects a failure now (Simulation::fail): it acts from the next step.
  void fail(int vehicle, int rotor, double lambda, double ramp_s = 0.0) { sim_->fail(vehicle, rotor, lambda, ramp_s); }

  bool terminated() const { return !why_.empty(); }
  bool truncated() const { return !terminated() && sim_->steps() >= total_steps_; }
  const std::string& termination() const { return why_; }  // "" while flying
  int num_flown() const { return static_cast<int>(flown_.size()); }
  const std::vector<int>& flown() const { return flown_; }
  size_t action_size() const { return options_.level == ActionLevel::kBuiltin ? 0 : kActionSize * flown_.size(); }
  size_t observation_size() const { return kObservationSize * flown_.size(); }
  const EnvOptions& options() const { return options_; }
  uint64_t seed() const { return seed_; }
  Simulation& sim() { return *sim_; }
  const Simulation& sim() const { return *sim_; }

 private:
  void check_end();

  WorldSpec spec_;
  EnvOptions options_;
  std::vector<int> flown_;
  std::unique_ptr<Simulation> sim_;
  std::vector<vehicles::Vec4> actions_;  // by flown vehicle, what its controller returns
  long long total_steps_ = 0;
  size_t events_seen_ = 0;
  uint64_t seed_ = 0;
  std::string why_;
};

// n copies of one world, copy k seeded seed + k at the start and seed + k +
// n * e at its e-th automatic reset (a copy that terminated or was truncated
// is reset at once, as Gymnasium's vector environments do: the observation
// returned is then the new episode's first, the last one is kept in
// final_observation). Copies are independent: copy k's trajectory is that of
// a serial Env with its seed, whatever the number of threads.
class VecEnv {
 public:
  VecEnv(const WorldSpec& spec, int n, const EnvOptions& options, uint64_t seed, int threads = 0);
  ~VecEnv();
  VecEnv(const VecEnv&) = delete;
  VecEnv& operator=(const VecEnv&) = delete;

  // Resets every copy (copy k to seed + k) and writes the observations (n x observation_size()).
  void reset(uint64_t seed, double* obs);
  // Steps every copy with its row of `actions` (n x action_size()), writes
  // the observations, and per copy whether it terminated or was truncated
  // (then reset). Throws as Env::step does, naming the copy, before any copy steps.
  void step(const double* actions, size_t size, double* obs, uint8_t* terminated, uint8_t* truncated);
  int size() const { return static_cast<int>(envs_.size()); }
  int threads() const { return static_cast<int>(workers_.size()) + 1; }
  Env& env(int k) { return *envs_.at(k); }
  size_t action_size() const { return envs_.front()->action_size(); }
  size_t observation_size() const { return envs_.front()->observation_size(); }
  // The last observation of the episode copy k ended in the latest step (for terminated or truncated copies).
  const std::vector<double>& final_observation(int k) const { return final_obs_.at(k); }
  const std::string& final_termination(int k) const { return final_why_.at(k); }

 private:
  void run_range(int worker);
  void parallel(int job);

  std::vector<std::unique_ptr<Env>> envs_;
  std::vector<long long> episodes_;
  std::vector<std::vector<double>> final_obs_;
  std::vector<std::string> final_why_;
  uint64_t seed_ = 0;
  // The job of the current round: 1 reset, 2 step, with its buffers.
  int job_ = 0;
  const double* actions_ = nullptr;
  double* obs_ = nullptr;
  uint8_t *terminated_ = nullptr, *truncated_ = nullptr;
  std::vector<std::string> errors_;
  // Worker threads (threads - 1 of them; the caller's thread takes the first share).
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_, done_;
  long long round_ = 0;
  int pending_ = 0;
  bool stop_ = false;
};

}  // namespace raven::worlds
