// A compiled scenario: the constant world model (bodies, rotors, rates,
// failures) and the mutable state of one run, stepped at a fixed dt.
//
//   sensors (rate, noise) -> inner loop (rate) -> delay line -> rotors -> Bullet
//   -> contacts (crash events) -> FCL separations (rate) -> log (rate)
//
// Its sources are named by pipeline stage: compile.cpp builds the world from
// the WorldSpec; step.cpp is the loop's body, Simulation::step(), a short
// sequence of stages in control.cpp (sensors, commands, formation, inner
// loops), failures.cpp (when a failure takes effect), rotors.cpp (prop-wash,
// delay line, rotors), crashes.cpp and separations.cpp; outputs.cpp is the
// run loop, run(), and its files. A vehicle's constant model and its
// per-step state: internal/vehicle.h.
#pragma once

#include <cmath>
#include <functional>
#include <map>
#include <set>
#include <memory>
#include <string>
#include <vector>

#include <optional>
#include <random>

#include <nlohmann/json.hpp>

#include "engine/collision_world.h"
#include "engine/delay_line.h"
#include "engine/log.h"
#include "engine/physics_world.h"
#include "engine/plane_grid.h"
#include "engine/random.h"
#include "engine/wind.h"
#include "engine/schedule.h"
#include "vehicles/failures.h"
#include "vehicles/quadrotor.h"
#include "worlds/sim/metrics.h"
#include "worlds/scenario/scenario.h"
#include "worlds/sim/watchdog.h"

namespace raven::worlds {

// Something that happened to a vehicle during a run.
struct Event {
  double t_s = 0.0;
  std::string vehicle;
  std::string
      kind;  // "crash", "collision", "failure", "down", "left_room" (worlds/sim/crashes.cpp), "health" (control.cpp)
  std::string detail;  // human-readable cause
};

// Per-vehicle figures of a run.
struct VehicleMetrics {
  std::string name;
  bool crashed = false;
  double crash_time_s = -1.0;
  // Down: the flight ended in a crash, or the vehicle came down to the floor
  // and stayed there while commanded to fly (worlds/sim/crashes.cpp,
  // kDownHeightM and kDownHoldS). Crashed implies down.
  bool down = false;
  double down_time_s = NAN;  // when it became down (the crash, or the start of the rest) [s]
  // Left the room: its centre went above the ceiling (room.size z: the room
  // has walls but no ceiling) or past a wall (a room without walls, or a
  // body through one), at left_room_time_s (worlds/sim/crashes.cpp).
  bool left_room = false;
  double left_room_time_s = NAN;            // [s]
  double max_position_error_m = 0.0;        // |target - p| over the run [m]
  double rms_position_error_m = 0.0;        // [m]
  double min_separation_m = 1e300;          // to any other object (FCL, signed) [m]
  std::string nearest_object;               // the object of min_separation
  double min_vehicle_separation_m = 1e300;  // to another vehicle [m]
  Eigen::Vector3d final_position_m = Eigen::Vector3d::Zero();
  FlightMetrics flight;  // ch. 3/5 figures from the controller-rate trace
  // The health monitor's decisions (scenario key health; else none).
  int degraded_decisions = 0;
  int false_detections = 0;        // degraded decisions before any failure of this vehicle
  double first_degraded_s = NAN;   // the first degraded decision [s]
  double detection_delay_s = NAN;  // the first one at or after its failure, less the failure's time [s]
};

// Figures of a formation mission (ch. 6).
struct SwarmMetrics {
  bool enabled = false;
  int failed_vehicle = -1;
  double failure_time_s = NAN;
  double tracking_error = 0.0;   // sqrt(sum_i integral |p_i - cmd_i|^2 dt) [m s^0.5] (table 6.1)
  double formation_error = 0.0;  // sqrt(integral sum_i e_i,form^2 dt) [rad s^0.5] (table 6.2)
  // sqrt(integral sum_i e_i,track^2 dt), e_i,track = theta_i - theta_i,cmd
  // the phase error of (6.11), over the vehicles the law flies [rad s^0.5]:
  // table 6.1's error as the thesis defines it (tracking_error above also
  // counts a vehicle's radial excursion and its chase after a moved command).
  double phase_tracking_error = 0.0;
  double d_min_m = INFINITY;  // smallest vehicle-vehicle distance over the run (fig. 6-10) [m]
  double d_min_time_s = NAN;
  double departure_radius_m = 0.0;      // failed vehicle's largest distance from its waypoint after the failure [m]
                                        // (NaN when the vehicle went down or the run faulted: not a wreck's figure)
  std::string departure_absent_reason;  // why departure_radius_m is absent ("" if present)
  bool failed_vehicle_down = false;     // the failed vehicle is down (crashed or resting on the floor)
  double failed_vehicle_down_time_s = NAN;
  std::map<std::string, int> collisions;  // by class: leading, trailing, opposite, pillar, wall, floor, other
  int vehicle_collisions = 0;             // vehicle-vehicle contacts (any pair)
  int obstacle_collisions = 0;            // vehicle-obstacle contacts
  int vehicles_left_room = 0;             // vehicles that left the room (VehicleMetrics::left_room)
};

struct RunSummary {
  std::string scenario, source, build;
  std::string dynamics = "bullet";  // how the vehicles were propagated (vehicles/dynamics.h)
  uint64_t seed = 0;
  // What reproduces the run (`raven run summary.json`): the scenario's text,
  // its content hash, the --set overrides and the command line.
  // The scenario as written, its hash, and as resolved (every key at its
  // effective value, as `raven config` prints it; written runs only).
  std::string scenario_text, scenario_hash, scenario_resolved;
  std::vector<std::string> overrides, command;
  // The loops flown: the inner loop of every vehicle (one name when all fly
  // the same, else "q1:mrac,q2:baseline"), and the formation's outer loop
  // ("adaptive" or "baseline"; "" without a formation).
  std::string inner_loop, outer_loop;
  std::optional<Fault> fault;  // set when the watchdog stopped the run
  double simulated_s = 0.0;
  long long steps = 0;
  double wall_s = 0.0;
  std::string state_hash;  // hash of every body's state at the end
  std::vector<VehicleMetrics> vehicles;
  std::vector<Event> events;
  SwarmMetrics swarm;
  // The health monitor's settings when the scenario has `health:` (the
  // summary then gains "health": each vehicle's first degraded decision,
  // its delay after the vehicle's failure, and the false detections).
  std::optional<formation::HealthConfig> health;
  // The mission manager's figures when a policy other than none flies
  // (policy, decisions, retired vehicles, time slowed), and what each
  // vehicle heard under limited communication; null otherwise.
  nlohmann::json mission, communication;
  // The files run() wrote into RunOptions::out_dir, by name, in the order
  // written (only what outputs asked for, and fault.json after a fault).
  std::vector<std::string> files;
  nlohmann::json to_json() const;
};

class Simulation;

// Who flies a vehicle, and what the controller hands back
// (Simulation::set_controller, worlds/sim/external.cpp):
//   kBuiltin: the scenario's own law; kRotorThrusts: four rotor thrusts [N]
//   (the mixer bypassed, saturation to [0, T_max] and the motor lag still
//   applied); kCollectiveAndTorques: U = (U1 collective [N], U2 roll [N],
//   U3 pitch [N], U4 yaw [N m]) through the allocator (vehicles::Mix), the
//   level at which the built-in laws command; kPosition: a setpoint (x, y,
//   z [m], yaw [rad]) flown by the vehicle's own inner loop; kAttitude: a
//   collective U1 [N] with roll and pitch [rad] and yaw rate [rad/s]
//   setpoints, flown at the controller rate by the hover PD's attitude loop
//   (vehicles::AttitudePd), behind the loop delay as every command.
enum class ActionLevel { kBuiltin, kRotorThrusts, kCollectiveAndTorques, kPosition, kAttitude };

// What a controller reads at a controller update: the motion-capture
// measurement (the world's rate, noise and bias; the loop delay acts on the
// output), the vehicle's command now (its scenario's steps, or the
// formation's waypoint) and the command's horizontal velocity.
struct ControllerInput {
  int vehicle = 0;
  double t_s = 0.0;
  vehicles::Measurement meas;
  Eigen::Vector4d command = Eigen::Vector4d::Zero();      // x, y, z [m], yaw [rad]
  Eigen::Vector2d command_v_W = Eigen::Vector2d::Zero();  // [m/s], world frame
};
// A controller: called at every controller update of its vehicle, returns
// the action at its level. It may throw; the exception leaves step().
using ControllerFn = std::function<vehicles::Vec4(const ControllerInput&)>;
// A controller of the user's flown by compare and sweep: each run (each
// mission) flies vehicle i with the controller `make(i)` returns, at
// `level`; a run needs a fresh one (its state is its own).
struct UserController {
  ActionLevel level = ActionLevel::kCollectiveAndTorques;
  std::function<ControllerFn(int vehicle)> make;
};

namespace internal {
class StageTimer;  // worlds/sim/internal/stage_timer.h
}  // namespace internal

// Wall time spent in each part of Simulation::step(), accumulated while a
// profile is attached (Simulation::set_profile; `raven bench` uses it).
// Timing reads the clock only: it changes nothing a step computes.
struct StepProfile {
  double sensors_s = 0.0;      // sensor models (Measure), at the sensor rate
  double outer_loop_s = 0.0;   // commands and the formation law, at the controller rate
  double inner_law_s = 0.0;    // UpdateInnerLoop (or the hover PD), at the controller rate
  double mixer_trace_s = 0.0;  // Mix, the controller-rate trace
  double propwash_s = 0.0;     // rotor disks and ThrustFactors
  double rotors_s = 0.0;       // failures, delay line, onboard damping, StepRotors, wrench to Bullet
  double physics_s = 0.0;      // PhysicsWorld::step (Bullet)
  double crashes_s = 0.0;      // contact and tilt checks
  double separations_s = 0.0;  // FCL queries and collision events, at the collision rate
  double metrics_s = 0.0;      // running tracking-error figures
  long long steps = 0;
  long long law_updates = 0;  // vehicle inner-loop updates
  long long separation_queries = 0;
};

// Wall time of the parts of building a simulation from its spec, filled by
// Simulation(spec, &setup) (`raven bench`'s "setup" section: what each
// mission of a sweep pays before its first step). The rest of the
// construction (Bullet's world, each vehicle's body, FCL shape, rotors and
// first measurement, the failure schedule) is the constructor's wall time
// less room_s, loops_s and hover_noise_s. Timing reads the clock only: it
// changes nothing built.
struct SetupProfile {
  double room_s = 0.0;         // floor, walls and obstacles in Bullet and FCL, their bounds
  double vehicles_s = 0.0;     // add_vehicle for every vehicle, all of it (includes the next two)
  double hover_noise_s = 0.0;  // HoverErrorNoise: the dead-zones' hover (from memory, the disk cache, or flown)
  double loops_s = 0.0;        // CompileInnerLoop: CARE, Lyapunov and the law's matrices
  int loops = 0;               // inner loops compiled
};

struct RunOptions {
  std::string out_dir;  // empty: write nothing
  // Called after every physics step (and once before the first), e.g. to
  // render frames; it may read the simulation, never change it.
  std::function<void(const Simulation&)> observer;
  bool progress = false;      // progress line on stderr
  std::string scenario_path;  // recorded in the summary
  // >= 0: end the run this long after the first failure takes effect (or at
  // duration_s, whichever is first). Sweeps use it to fly only the failure
  // and its recovery; a run without a failure flies its whole duration.
  double stop_after_failure_s = -1.0;
  std::vector<std::string> command;  // the command line, recorded in the summary
  // Called with every row of the time series (log_columns() order: the rows
  // timeseries.csv gets, whether or not it is written), e.g. to keep the
  // series in memory (the Python module). Like the observer, it reads only.
  std::function<void(const std::vector<double>& row)> on_row;
  // Checked after every step (after the observer): true ends the run there.
  std::function<bool()> stop;
  // Null: run() takes out_dir's lock as a "run" (engine::TakeOutputLock)
  // and publishes its files together at its end. Set: the run is one of
  // several results published together (a compare's), whose writer holds
  // out_dir's lock; its files are staged into *publication instead.
  engine::Publication* publication = nullptr;
};

// For `raven validate`: the no-failure hover that sizes an adaptive law's
// dead-zones (3.19) is flown for at most 400,000 physics steps (about 1 s),
// enough to check that the vehicle hovers; a longer one (a small dt) is
// then sized by the law's design model, and flown by the run that needs it.
// Off by default; a value from the caches is used either way.
void CheckDeadZoneHoversOnly(bool on);

class Simulation {
 public:
  // `setup` (null: off) receives the wall time of the construction's parts.
  explicit Simulation(const WorldSpec& spec, SetupProfile* setup = nullptr);
  ~Simulation();

  // Advances one physics step (none once the watchdog has found a fault).
  void step();
  // Accumulates the wall time of each part of step() into *p (null: off).
  void set_profile(StepProfile* p) { profile_ = p; }
  // Runs to spec.duration_s, writing outputs if opts.out_dir is set.
  RunSummary run(const RunOptions& opts = {});

  double time_s() const;
  const WorldSpec& spec() const { return spec_; }
  engine::BodyState vehicle_state(int i) const;
  const vehicles::RotorSetState& rotor_state(int i) const;
  // Hash of every dynamic body's state and every rotor's state.
  std::string state_hash() const;
  const std::vector<Event>& events() const { return events_; }
  // The watchdog's fault, once a step produced one; the run stops there.
  const std::optional<Fault>& fault() const { return fault_; }
  // Rotor thrusts last commanded to vehicle i by its controller [N].
  const vehicles::Vec4& rotor_command(int i) const;
  // Fault injection (tests, and the scenario's `inject`): a force [N, body
  // frame, at the centre of mass] added to vehicle i during the next step,
  // and the inner-loop state to corrupt (null for hover_pd).
  void inject_force(int i, const Eigen::Vector3d& f_B);
  vehicles::InnerLoopState* mutable_inner_state(int i);
  const std::vector<VehicleMetrics>& metrics() const { return metrics_; }
  int num_vehicles() const { return static_cast<int>(vehicles_.size()); }
  // True once vehicle i's flight has ended in a crash.
  bool crashed(int i) const;
  // True once vehicle i is down: crashed, or resting on the floor for
  // kDownHoldS while commanded to fly (worlds/sim/crashes.cpp).
  bool down(int i) const;
  // Position command of vehicle i now [m].
  Eigen::Vector3d command(int i) const;
  // The inner loop's collective health estimate (1 for loops without one).
  double health_estimate(int i) const;
  // The health monitor's decision for vehicle i now (false without `health`).
  bool degraded(int i) const;
  // True once the mission manager has retired vehicle i (policy retire).
  bool retired(int i) const;
  // (U1, U2, U3, U4) of the thrusts last commanded to vehicle i.
  Eigen::Vector4d control_input(int i) const;
  // Vehicle i's inner-loop state, or null for the hover_pd stand-in.
  const vehicles::InnerLoopState* inner_state(int i) const;
  const vehicles::InnerLoopModel* inner_model(int i) const;
  // The formation's last output (empty unless the scenario has a formation).
  const formation::CircleOutput& formation_output() const { return formation_.circle_out; }
  const SwarmMetrics& swarm() const { return swarm_; }
  // Vehicle i's trace at the controller rate (for metrics and plots).
  const std::vector<TraceSample>& trace(int i) const;
  // Column names and the current row of the time series.
  std::vector<std::string> log_columns() const;
  std::vector<double> log_row() const;

  // Your own controller (worlds/sim/external.cpp). set_controller: vehicle
  // i is flown by `fn` at `level` from its next controller update on
  // (kBuiltin or an empty fn: its own law again). A non-finite action is the
  // built-in laws' controller_fault (the motors hold the last command, the
  // watchdog stops the run). Throws std::out_of_range for a vehicle that
  // does not exist.
  void set_controller(int i, ActionLevel level, ControllerFn fn);
  ActionLevel action_level(int i) const;
  // True when the next step() runs the controllers (a controller update).
  bool control_due() const;
  // The measurement vehicle i's controller will read at the next step(),
  // exactly (the sensor model sampled on a copy of its noise stream), and
  // the command it will read then: exact for commands from the scenario's
  // steps; under a formation the last waypoint (the formation law runs in
  // the step, from all the measurements).
  vehicles::Measurement next_measurement(int i) const;
  Eigen::Vector4d next_command(int i, Eigen::Vector2d* velocity_W = nullptr) const;
  // A failure while flying: from the next step on, rotor `rotor` (0-3, -1
  // all) of vehicle i keeps `lambda` in (0, 1] of its thrust (reached over
  // ramp_s, 0: at once), as a scenario failure whose time is now (the same
  // state, step for step). Throws std::out_of_range (vehicle, rotor) or
  // std::invalid_argument (lambda, ramp_s).
  void fail(int i, int rotor, double lambda, double ramp_s = 0.0);
  // Physics steps taken.
  long long steps() const { return step_; }

  // One flight shared by the missions of a theta_fail sweep that differ only
  // in their first failure (worlds/experiments/sweep_prefix.cpp). Before the
  // first step: the first failure (a phase failure) is held, never taking
  // effect, and at each controller step where its vehicle crosses phases[k]
  // (the test a failure at phases[k] would make, at the same point of the
  // step), on_cross(k) is called, once per k. on_cross may fork; the copy
  // calls take_first_failure(f, seed) there and is from then on the mission
  // whose first failure is f and whose seed is `seed`: f takes effect at this
  // step, as it would have in that mission flown from t = 0. The seed's
  // streams start afresh, which is that mission's state only when nothing
  // drew from them before (no sensor noise, no dropped links).
  void hold_first_failure(std::vector<double> phases, std::function<void(int)> on_cross);
  void take_first_failure(const vehicles::FailureSpec& f, uint64_t seed);

 private:
  struct Vehicle;   // one vehicle's model and state (worlds/sim/internal/vehicle.h)
  struct Recorder;  // the time series and the last rows of a run (outputs.cpp)
  // A static object's bound for the separation broad phase: the segment
  // [lo, hi] swept by radius_m (0: a plane, never pruned).
  struct StaticBound {
    Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
    double radius_m = 0.0;
  };

  // The formation's outer loop as flown (compile.cpp sets it up, control.cpp
  // steps it, outputs.cpp reports it): the circle law's state and last
  // output, the mission manager, and limited communication.
  struct FormationRun {
    formation::CircleState circle;
    formation::CircleOutput circle_out;
    formation::MissionState mission;  // key mission (formation/mission.h)
    std::vector<formation::MissionAction> mission_actions;
    double slowed_s = 0.0;                               // time the formation flew at slow_rate [s]
    double mission_rate = 1.0;                           // the formation's time scale now (CircleSlots::rate)
    bool comm_limited = false;                           // formation.communication other than all-to-all
    formation::CommState comm;                           // then each vehicle's outer loop and the links
    std::mt19937_64 comm_rng;                            // the links' drops (stream "comm_drop")
    std::vector<double> comm_heard_sum, comm_max_age_s;  // per vehicle: others known, summed; oldest message used
    long long comm_samples = 0;
  };
  // Separation tracking (separations.cpp; compile.cpp registers the room and
  // the obstacles): what the FCL queries found last and what is in contact.
  struct Separations {
    std::map<std::pair<int, int>, bool> touching;            // collision pairs in contact now
    double d_min_now = INFINITY;                             // vehicle-vehicle distance at the last query [m]
    std::vector<int> obstacle_ids;                           // collision ids of obstacles
    std::vector<StaticBound> static_bounds;                  // by collision id, below num_static
    std::vector<Eigen::Vector3d> centres;                    // vehicle positions at the last query [m]
    std::set<std::pair<size_t, size_t>> touching_vehicles;   // vehicle pairs (i < j) in contact now
    engine::PlaneGrid pair_grid;                             // query_separations' broad phase over centres
    std::vector<std::pair<size_t, size_t>> pair_candidates;  // its scratch: the pairs (i < j) it leaves
    std::pair<size_t, size_t> seed_pair{0, 0};               // the pair whose distance seeded d_min_now
    double seed_m = NAN;                                     // that distance (NaN: no seed this query) [m]
    int floor_id = -1;
    int num_static = 0;  // collision ids below this are the room and obstacles
  };

  // compile.cpp: the world built from the spec.
  int add_static(const std::string& name, const engine::ShapeSpec& shape, const Eigen::Vector3d& p, int group);
  void add_room();
  void bound_obstacles();
  void add_vehicle(int i, int delay_steps, SetupProfile* setup);
  void schedule_mission();
  // control.cpp: sensors, commands, the formation, the inner loops.
  void sense();
  void update_commands();
  void outer_loop();
  void control(internal::StageTimer& timer);
  void record_traces();
  // failures.cpp: when the scenario's failures take effect.
  void trigger_phase_failures();
  void apply_failures();
  // rotors.cpp: prop-wash, the delay line, the rotors, the wrench on the body.
  void apply_propwash();
  void drive_rotors();
  void propagate_models();
  // step.cpp: the scenario's `inject` entries due now (a testing aid,
  // worlds/sim/watchdog.h), the watchdog's reading of every vehicle (the
  // first fault, if any), and the running tracking-error figures.
  void apply_injections();
  std::optional<Fault> check_state() const;
  void update_errors();
  // crashes.cpp: contact and tilt checks, and whether a vehicle is down.
  void check_crashes();
  void check_down();
  void check_room();
  // separations.cpp: FCL distances, minima and collision events.
  void query_separations();
  void update_collision_poses();
  void seed_vehicle_minimum();
  void collect_pair_candidates();
  void separate_vehicles(size_t i, size_t j);
  void separate_from_statics(size_t i);
  double vehicle_pair_bound(size_t i, size_t j) const;
  bool was_touching(int a, int b) const;
  void record_nearest(size_t i, int other, double d);
  void record_contact(size_t i, int other, bool is_vehicle, double d);
  std::string collision_class(int a, int b_collision_id) const;
  // outputs.cpp: the run loop and its files.
  void fly(const RunOptions& opts, Recorder& rec);
  bool failure_window_over(const RunOptions& opts, double* first_failure_s) const;
  RunSummary summarize(const RunOptions& opts);
  // external.cpp: a user's controller at a controller update; true when it
  // set the motors' command (false: the built-in law flies, e.g. to a setpoint).
  bool external_control(Vehicle& v, double t_s);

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
  vehicles::FailureSchedule failures_;  // the specs as written and when each takes effect
  std::vector<double> last_phase_;      // for phase-crossing detection
  // hold_first_failure's phases, which of them were crossed, and the
  // failure take_first_failure chose (applied at the end of the trigger).
  struct HeldFailure {
    std::vector<double> phases;
    std::vector<char> crossed;
    std::function<void(int)> on_cross;
    std::optional<vehicles::FailureSpec> taken;
  };
  std::optional<HeldFailure> held_;
  FormationRun formation_;  // the formation, its mission manager and communication
  SwarmMetrics swarm_;
  Separations seps_;                     // distances, contacts and collision events
  std::vector<int> first_fast_contact_;  // check_crashes' scratch: per body, its first fast contact (-1: none)
  std::optional<Fault> fault_;           // the watchdog's verdict (worlds/sim/watchdog.h)
  std::vector<engine::WindAt> winds_;    // the air at each vehicle (key wind; empty: still air)
  StepProfile* profile_ = nullptr;
};

// Build identification (git hash) compiled into the binary.
const char* BuildHash();

}  // namespace raven::worlds
