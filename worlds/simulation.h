// A compiled scenario: the constant world model (bodies, rotors, rates,
// failures) and the mutable state of one run, stepped at a fixed dt.
//
//   sensors (rate, noise) -> inner loop (rate) -> delay line -> rotors -> Bullet
//   -> contacts (crash events) -> FCL separations (rate) -> log (rate)
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/collision_world.h"
#include "engine/delay_line.h"
#include "engine/log.h"
#include "engine/physics_world.h"
#include "engine/random.h"
#include "engine/schedule.h"
#include "worlds/metrics.h"
#include "worlds/scenario.h"

namespace raven::worlds {

// Something that happened to a vehicle during a run.
struct Event {
  double t_s = 0.0;
  std::string vehicle;
  std::string kind;    // "crash", "collision", "failure"
  std::string detail;  // human-readable cause
};

// Per-vehicle figures of a run.
struct VehicleMetrics {
  std::string name;
  bool crashed = false;
  double crash_time_s = -1.0;
  double max_position_error_m = 0.0;  // |target - p| over the run [m]
  double rms_position_error_m = 0.0;  // [m]
  double min_separation_m = 1e300;    // to any other object (FCL, signed) [m]
  std::string nearest_object;         // the object of min_separation
  double min_vehicle_separation_m = 1e300;  // to another vehicle [m]
  Eigen::Vector3d final_position_m = Eigen::Vector3d::Zero();
  FlightMetrics flight;  // ch. 3/5 figures from the controller-rate trace
};

struct RunSummary {
  std::string scenario, source, build;
  uint64_t seed = 0;
  double simulated_s = 0.0;
  long long steps = 0;
  double wall_s = 0.0;
  std::string state_hash;  // hash of every body's state at the end
  std::vector<VehicleMetrics> vehicles;
  std::vector<Event> events;
  nlohmann::json to_json() const;
};

class Simulation;

struct RunOptions {
  std::string out_dir;          // empty: write nothing
  // Called after every physics step (and once before the first), e.g. to
  // render frames; it may read the simulation, never change it.
  std::function<void(const Simulation&)> observer;
  bool progress = false;        // progress line on stderr
  std::string scenario_path;    // recorded in the summary
};

class Simulation {
 public:
  explicit Simulation(const WorldSpec& spec);
  ~Simulation();

  // Advances one physics step.
  void step();
  // Runs to spec.duration_s, writing outputs if opts.out_dir is set.
  RunSummary run(const RunOptions& opts = {});

  double time_s() const;
  const WorldSpec& spec() const { return spec_; }
  engine::BodyState vehicle_state(int i) const;
  const vehicles::RotorSetState& rotor_state(int i) const;
  // Hash of every dynamic body's state and every rotor's state.
  std::string state_hash() const;
  const std::vector<Event>& events() const { return events_; }
  const std::vector<VehicleMetrics>& metrics() const { return metrics_; }
  int num_vehicles() const { return static_cast<int>(vehicles_.size()); }
  // True once vehicle i's flight has ended in a crash.
  bool crashed(int i) const;
  // Position command of vehicle i now [m].
  Eigen::Vector3d command(int i) const;
  // The inner loop's collective health estimate (1 for loops without one).
  double health_estimate(int i) const;
  // (U1, U2, U3, U4) of the thrusts last commanded to vehicle i.
  Eigen::Vector4d control_input(int i) const;
  // Vehicle i's trace at the controller rate (for metrics and plots).
  const std::vector<TraceSample>& trace(int i) const;
  // Column names and the current row of the time series.
  std::vector<std::string> log_columns() const;
  std::vector<double> log_row() const;

 private:
  struct Vehicle;
  void sense_and_control();
  void check_crashes();
  void query_separations();

  WorldSpec spec_;
  engine::PhysicsWorld world_;
  engine::CollisionWorld collision_;
  engine::Rate sensor_rate_, controller_rate_, log_rate_, collision_rate_;
  std::vector<std::unique_ptr<Vehicle>> vehicles_;
  std::vector<engine::BodyHandle> static_bodies_;
  std::vector<Event> events_;
  std::vector<VehicleMetrics> metrics_;
  std::vector<double> sq_error_sum_;
  long long error_samples_ = 0;
  long long step_ = 0;
};

// The command (x, y, z [m], yaw [rad]) of a controller at time t.
Eigen::Vector4d CommandAt(const ControllerSpec& c, double t_s);

// Build identification (git hash) compiled into the binary.
const char* BuildHash();

}  // namespace raven::worlds
