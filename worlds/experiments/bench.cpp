#include "worlds/experiments/bench.h"
#include "engine/cores.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "engine/disk_cache.h"
#include "engine/log.h"
#include "engine/physics_world.h"
#include "engine/process.h"
#include "worlds/experiments/command_error.h"
#include "worlds/experiments/data_paths.h"
#include "vehicles/quadrotor.h"
#include "vehicles/quadrotor_params.h"
#include "worlds/scenario/scenario.h"
#include "worlds/sim/simulation.h"
#include "worlds/sim/env.h"
#include "worlds/experiments/sweep.h"
#include "render/video.h"
#include "worlds/mission_render/mission_renderer.h"

namespace raven::worlds {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using nlohmann::json;

[[noreturn]] void Fail(const std::string& msg, int code) {
  std::fprintf(stderr, "raven: error: %s\n", msg.c_str());
  throw CommandFailed(code);
}

double Seconds(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::vector<double> LoadAverage() {
  std::ifstream in("/proc/loadavg");
  double a = NAN, b = NAN, c = NAN;
  in >> a >> b >> c;
  return {a, b, c};
}

std::string LoadText() {
  const std::vector<double> l = LoadAverage();
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.2f %.2f %.2f", l[0], l[1], l[2]);
  return buf;
}

// Resident-set figures of this process from /proc/self/status [MB].
double StatusMb(const char* key) {
  std::ifstream in("/proc/self/status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind(key, 0) == 0) {
      std::istringstream ss(line.substr(std::string(key).size()));
      double kb = NAN;
      ss >> kb;
      return kb / 1024.0;
    }
  return NAN;
}
// Resets the peak resident set (VmHWM) to the current one; false if the
// kernel does not allow it (then peaks include everything before).
bool ResetPeakRss() {
  std::ofstream out("/proc/self/clear_refs");
  out << "5";
  out.flush();
  return static_cast<bool>(out);
}

struct Figure {
  std::string section, name, unit;
  std::vector<double> samples;
  double load1 = NAN;  // 1-minute load average when it was measured
  json extra = json::object();
  double median() const {
    std::vector<double> s = samples;
    std::sort(s.begin(), s.end());
    const size_t n = s.size();
    return n % 2 ? s[n / 2] : 0.5 * (s[n / 2 - 1] + s[n / 2]);
  }
  double min() const { return *std::min_element(samples.begin(), samples.end()); }
  double max() const { return *std::max_element(samples.begin(), samples.end()); }
};

struct Bench {
  bool quick = false;
  int reps = 3;
  std::string worlds_dir;
  std::vector<Figure> figures;
  std::vector<std::string> skipped;  // figures that could not be taken, and why

  Figure& add(const std::string& section, const std::string& name, const std::string& unit, std::vector<double> samples,
              json extra = json::object()) {
    Figure f;
    f.section = section;
    f.name = name;
    f.unit = unit;
    f.samples = std::move(samples);
    f.load1 = LoadAverage()[0];
    f.extra = std::move(extra);
    figures.push_back(f);
    const Figure& g = figures.back();
    std::printf("| %-9s | %-58s | %12.4g | %12.4g | %12.4g | %-14s | %5.2f |\n", g.section.c_str(), g.name.c_str(),
                g.median(), g.min(), g.max(), g.unit.c_str(), g.load1);
    std::fflush(stdout);
    return figures.back();
  }
  const Figure* find(const std::string& section, const std::string& name) const {
    for (const auto& f : figures)
      if (f.section == section && f.name == name) return &f;
    return nullptr;
  }
  // One warm-up call, then `reps` measured calls of `once`.
  std::vector<double> repeat(const std::function<double()>& once, int n = -1) const {
    once();
    std::vector<double> out;
    for (int i = 0; i < (n > 0 ? n : reps); ++i) out.push_back(once());
    return out;
  }
  std::string read_world(const std::string& file) const {
    const std::string path = worlds_dir + "/" + file;
    std::ifstream in(path, std::ios::binary);
    if (!in) Fail("--worlds: cannot read " + path, 2);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
};

// ---------------------------------------------------------------- scenarios

// Radius of a circle of N slots with at least 1.38 m between neighbours (the
// pillar mission's spacing), never less than its 1.5 m.
double CircleRadius(int n) { return n < 4 ? 1.5 : std::max(1.5, 0.69 / std::sin(M_PI / n)); }

// The scenario generator: worlds/circle_pillar.yaml with N vehicles on a
// circle that grows with N (1.38 m between neighbours, 0.6 m/s along it),
// in a room that holds it, without the failure (every vehicle flies the
// whole mission). N = 1 is worlds/hover.yaml with
// the baseline inner loop (a formation has at least 2 slots).
WorldSpec MissionSpec(const Bench& b, int n, double duration_s, std::vector<std::string> extra = {}) {
  std::vector<std::string> sets;
  std::string text;
  if (n == 1) {
    text = b.read_world("hover.yaml");
    sets = {"vehicles.0.controller.type=baseline"};
  } else {
    text = b.read_world("circle_pillar.yaml");
    const double r = CircleRadius(n);
    const double side = std::max(8.0, std::ceil(2 * r + 4));
    char buf[96];
    sets = {"formation.vehicles=" + std::to_string(n), "failures=[]"};
    std::snprintf(buf, sizeof buf, "formation.radius=%.3f", r);
    sets.push_back(buf);
    // 0.6 m/s on the circle whatever its radius, as the pillar mission flies.
    std::snprintf(buf, sizeof buf, "formation.omega=%.6f", 0.6 / r);
    sets.push_back(buf);
    std::snprintf(buf, sizeof buf, "room.size=[%.0f, %.0f, 4]", side, side);
    sets.push_back(buf);
  }
  char d[48];
  std::snprintf(d, sizeof d, "duration=%.6g", duration_s);
  sets.push_back(d);
  for (auto& s : extra) sets.push_back(s);
  return ParseScenario(text, "bench:N=" + std::to_string(n), sets);
}

struct MissionTiming {
  double steps_per_s = 0.0, realtime = 0.0;
};

MissionTiming TimeMission(const WorldSpec& spec, StepProfile* profile = nullptr) {
  Simulation sim(spec);
  if (profile) sim.set_profile(profile);
  const long long steps = std::llround(spec.duration_s / spec.dt_s);
  const auto t0 = Clock::now();
  for (long long k = 0; k < steps; ++k) sim.step();
  const double wall = Seconds(t0);
  MissionTiming m;
  m.steps_per_s = steps / wall;
  m.realtime = spec.duration_s / wall;
  return m;
}

// ------------------------------------------------------------- physics only

// N vehicle bodies in a Bullet world with the same static bodies and
// collision groups as a mission (floor and walls, the pillar), or none
// (`room` false: the peers' 4 free boxes), each pushed by 4 rotor forces and
// a yaw torque from an altitude PD: the physics work of a mission step.
double PhysicsStepsPerSecond(int n, long long steps, bool room) {
  engine::PhysicsWorld world(engine::WorldConfig{1e-3, 9.81});
  const vehicles::QuadrotorParams p = vehicles::BuiltinParams("draganflyer");
  const double r = CircleRadius(std::max(n, 2));
  const double half = std::max(8.0, std::ceil(2 * r + 4)) / 2;
  if (room) {
    auto add_static = [&](const engine::ShapeSpec& shape, const Eigen::Vector3d& pos, int group) {
      engine::BodyDef d;
      d.name = "static";
      d.shape = shape;
      d.p_WB = pos;
      d.group = group;
      d.mask = 2;
      world.add_body(d);
    };
    using engine::ShapeSpec;
    add_static(ShapeSpec::Plane(Eigen::Vector3d::UnitZ(), 0.0), Eigen::Vector3d::Zero(), 1);
    add_static(ShapeSpec::Plane(-Eigen::Vector3d::UnitX(), -half), Eigen::Vector3d::Zero(), 1);
    add_static(ShapeSpec::Plane(Eigen::Vector3d::UnitX(), -half), Eigen::Vector3d::Zero(), 1);
    add_static(ShapeSpec::Plane(-Eigen::Vector3d::UnitY(), -half), Eigen::Vector3d::Zero(), 1);
    add_static(ShapeSpec::Plane(Eigen::Vector3d::UnitY(), -half), Eigen::Vector3d::Zero(), 1);
    add_static(ShapeSpec::Cylinder(0.15, 3.0), Eigen::Vector3d(0, 0, 1.5), 4);
  }
  std::vector<engine::BodyHandle> bodies;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / std::max(n, 1);
    engine::BodyDef bd =
        vehicles::MakeBodyDef(p, "q" + std::to_string(i), Eigen::Vector3d(r * std::cos(a), r * std::sin(a), 1.0), 0.0);
    bd.group = 2;
    bd.mask = 1;
    bodies.push_back(world.add_body(bd));
  }
  const double hover = p.mass_kg * 9.81 / 4;
  const double L = p.arm_m;
  const Eigen::Vector3d arms[4] = {{L, 0, 0}, {0, L, 0}, {-L, 0, 0}, {0, -L, 0}};
  const auto t0 = Clock::now();
  for (long long k = 0; k < steps; ++k) {
    for (const auto& b : bodies) {
      const engine::BodyState s = world.state(b);
      const double f = hover + 0.5 * (1.0 - s.p_WB.z()) - 0.3 * s.v_WB_W.z();
      for (const auto& arm : arms) world.apply_force_B(b, Eigen::Vector3d(0, 0, f), arm);
      world.apply_torque_B(b, Eigen::Vector3d(0, 0, -0.01 * s.w_WB_W.z()));
    }
    world.step();
  }
  return steps / Seconds(t0);
}

// ------------------------------------------------------------------ sections

const int kSizes[] = {1, 4, 16, 64};

void RunPhysics(Bench& b) {
  for (int n : kSizes) {
    const long long steps = (b.quick ? 4000 : 40000) / (n >= 16 ? n / 4 : 1);
    b.add("physics", "Bullet only, N=" + std::to_string(n) + " bodies + room, 1 kHz", "steps/s",
          b.repeat([&] { return PhysicsStepsPerSecond(n, steps, true); }), {{"N", n}, {"steps", steps}});
  }
}

double MissionSeconds(const Bench& b, int n) {
  if (b.quick) return n >= 64 ? 0.3 : n >= 16 ? 1.0 : 2.0;
  return n >= 64 ? 10.0 : n >= 16 ? 15.0 : 30.0;
}

void RunMissions(Bench& b) {
  for (int n : kSizes) {
    const WorldSpec spec = MissionSpec(b, n, MissionSeconds(b, n));
    std::vector<double> rt;
    const std::vector<double> sps = b.repeat([&] {
      const MissionTiming m = TimeMission(spec);
      rt.push_back(m.realtime);
      return m.steps_per_s;
    });
    rt.erase(rt.begin());  // the warm-up
    const std::string tag = "N=" + std::to_string(n) + (n == 1 ? " (hover.yaml, baseline)" : " on the circle");
    const json ex = {{"N", n}, {"simulated_s", spec.duration_s}, {"dt_s", spec.dt_s}};
    b.add("mission", "full step, " + tag, "steps/s", sps, ex);
    b.add("mission", "real-time factor, " + tag, "x real time", rt, ex);
    if (const Figure* phys = b.find("physics", "Bullet only, N=" + std::to_string(n) + " bodies + room, 1 kHz")) {
      // Cost ratio full/physics per step = physics rate / full rate; the
      // spread pairs the slowest with the fastest.
      std::vector<double> ratio;
      for (double s : sps) ratio.push_back(phys->median() / s);
      b.add("ratio", "full step / physics-only step, N=" + std::to_string(n), "x", ratio, ex);
    }
  }
  // The pillar mission as written (its failure, the downed vehicle's contact).
  {
    const WorldSpec spec = ParseScenario(b.read_world("circle_pillar.yaml"), "circle_pillar.yaml",
                                         {"duration=" + std::string(b.quick ? "3" : "30")});
    std::vector<double> rt;
    b.repeat([&] {
      rt.push_back(TimeMission(spec).realtime);
      return 0.0;
    });
    rt.erase(rt.begin());
    b.add("mission", "real-time factor, circle_pillar.yaml as written (4 veh.)", "x real time", rt,
          {{"N", 4}, {"simulated_s", spec.duration_s}});
  }
}

// Per-part cost of a step [us per physics step], from profiled runs.
void RunParts(Bench& b, int n) {
  const WorldSpec spec = MissionSpec(b, n, MissionSeconds(b, n));
  std::vector<StepProfile> profiles;
  b.repeat([&] {
    StepProfile p;
    TimeMission(spec, &p);
    profiles.push_back(p);
    return 0.0;
  });
  profiles.erase(profiles.begin());
  struct Part {
    const char* name;
    double StepProfile::*field;
  };
  const Part parts[] = {{"sensors", &StepProfile::sensors_s},
                        {"outer loop (commands + formation law)", &StepProfile::outer_loop_s},
                        {"inner-loop laws", &StepProfile::inner_law_s},
                        {"mixer + controller-rate trace", &StepProfile::mixer_trace_s},
                        {"prop-wash", &StepProfile::propwash_s},
                        {"rotor model (delay, damping, StepRotors, wrench)", &StepProfile::rotors_s},
                        {"Bullet step", &StepProfile::physics_s},
                        {"crash checks", &StepProfile::crashes_s},
                        {"collision queries (FCL, events)", &StepProfile::separations_s},
                        {"error metrics", &StepProfile::metrics_s}};
  for (const Part& part : parts) {
    std::vector<double> us;
    for (const auto& p : profiles) us.push_back(1e6 * (p.*(part.field)) / p.steps);
    b.add("parts", std::string(part.name) + ", N=" + std::to_string(n), "us/step", us, {{"N", n}});
  }
  std::vector<double> q;
  for (const auto& p : profiles) q.push_back(1e6 * p.separations_s / std::max(1LL, p.separation_queries));
  b.add("parts", "one collision query set (all pairs), N=" + std::to_string(n), "us/query", q, {{"N", n}});
}

void RunLaws(Bench& b) {
  for (const char* law : {"baseline", "mrac", "cmrac", "apc", "bgf", "capc", "tdr"}) {
    WorldSpec spec;
    try {
      spec = MissionSpec(b, 4, b.quick ? 1.0 : 10.0, {std::string("vehicles.0.controller.type=") + law});
      Simulation probe(spec);  // the law compiles for this world (or says why not)
    } catch (const ScenarioError& e) {
      std::printf("| laws      | inner loop %s skipped: %s\n", law, e.what());
      b.skipped.push_back(std::string("laws: ") + law + ": " + e.what());
      continue;
    }
    std::vector<double> us;
    b.repeat([&] {
      StepProfile p;
      TimeMission(spec, &p);
      us.push_back(1e6 * p.inner_law_s / std::max(1LL, p.law_updates));
      return 0.0;
    });
    us.erase(us.begin());
    b.add("laws", std::string("inner loop ") + law + ", one vehicle update (100 Hz)", "us/update", us, {{"law", law}});
  }
}

SweepDefinition SmallGrid(const Bench& b, int phases) {
  SweepDefinition d;
  d.world_path = b.worlds_dir + "/circle_pillar.yaml";
  d.world_text = b.read_world("circle_pillar.yaml");
  // Phases just ahead of the vehicle's start, so each failure comes early.
  for (int k = 0; k < phases; ++k) d.theta_rad.push_back(std::remainder(-2.9 + 0.2 * k, 2 * M_PI));
  d.severity = {0.75};
  d.combos = ParseCombos("bi-bo,ai-ao");
  d.after_failure_s = b.quick ? 1.0 : 5.0;
  return d;
}

SweepResult TimeSweep(const SweepDefinition& d, int jobs) {
  const fs::path dir = fs::temp_directory_path() / ("raven_bench_sweep_" + std::to_string(getpid()));
  fs::remove_all(dir);
  SweepOptions o;
  o.out_dir = dir.string();
  o.jobs = jobs;
  o.progress = false;
  o.plots = false;
  const SweepResult r = RunSweep(d, o);
  fs::remove_all(dir);
  // A failed mission is a row like any other (its time counts); the figure
  // says how many there were.
  return r;
}

int Cores() { return engine::CoresAvailable(); }

void RunSweeps(Bench& b) {
  const SweepDefinition d = SmallGrid(b, b.quick ? 2 : 4);
  const int cores = Cores();
  for (int jobs : {1, cores}) {
    std::vector<double> rt;
    long long failed = 0;
    const std::vector<double> mps = b.repeat([&] {
      const SweepResult r = TimeSweep(d, jobs);
      rt.push_back(r.simulated_s / r.wall_s);
      failed = r.failed;
      return r.ran / r.wall_s;
    });
    rt.erase(rt.begin());
    const std::string label =
        std::to_string(d.size()) + " missions, " + std::to_string(jobs) + " thread" + (jobs == 1 ? "" : "s");
    const json ex = {
        {"missions", d.size()}, {"jobs", jobs}, {"after_failure_s", d.after_failure_s}, {"failed_missions", failed}};
    b.add("sweep", "pillar grid, " + label, "missions/s", mps, ex);
    b.add("sweep", "pillar grid, " + label + ", simulated/wall", "x real time", rt, ex);
  }
}

void RunMemory(Bench& b) {
  // Peak resident set of one 64-vehicle mission, from construction to end.
  {
    const bool reset = ResetPeakRss();
    const WorldSpec spec = MissionSpec(b, 64, b.quick ? 1.0 : 30.0);
    Simulation sim(spec);
    sim.run();
    b.add("memory", "peak RSS, 64-vehicle mission of " + std::to_string(static_cast<int>(spec.duration_s)) + " s", "MB",
          {StatusMb("VmHWM:")}, {{"peak_reset", reset}, {"simulated_s", spec.duration_s}});
  }
  // Peak resident set of sweeps of growing size: it must not grow.
  for (int phases : {b.quick ? 2 : 4, b.quick ? 8 : 32}) {
    const SweepDefinition d = SmallGrid(b, phases);
    const bool reset = ResetPeakRss();
    const SweepResult r = TimeSweep(d, Cores());
    b.add("memory", "peak RSS, sweep of " + std::to_string(d.size()) + " missions, all cores", "MB",
          {StatusMb("VmHWM:")},
          {{"peak_reset", reset}, {"missions", d.size()}, {"failed_missions", r.failed}, {"failures", r.failures}});
  }
}

void RunRender(Bench& b) {
  if (render::FindExecutable("ffmpeg").empty()) {
    std::printf("| render    | skipped: ffmpeg is not on PATH\n");
    b.skipped.push_back("render: ffmpeg is not on PATH");
    return;
  }
  const WorldSpec spec = MissionSpec(b, 4, b.quick ? 0.5 : 4.0);
  for (const auto& size : std::vector<std::pair<int, int>>{{640, 480}, {1280, 720}}) {
    std::vector<double> total;
    const std::vector<double> fps = b.repeat([&] {
      RenderOptions ro;
      ro.width = size.first;
      ro.height = size.second;
      ro.video_path = (fs::temp_directory_path() / ("raven_bench_" + std::to_string(getpid()) + ".mp4")).string();
      const auto t0 = Clock::now();
      MissionRenderer mr(spec, ro);
      Simulation sim(spec);
      RunOptions run;
      run.observer = [&](const Simulation& s) { mr.observe(s); };
      sim.run(run);
      mr.finish();
      total.push_back(mr.frames() / Seconds(t0));
      fs::remove(ro.video_path);
      return mr.frames() / (mr.render_wall_s() + mr.output_wall_s());
    });
    total.erase(total.begin());
    const std::string s = std::to_string(size.first) + "x" + std::to_string(size.second);
    b.add("render", s + " birdseye: draw + read back + pipe to ffmpeg", "frames/s", fps,
          {{"width", size.first}, {"height", size.second}});
    b.add("render", s + " end to end (simulate, render, H.264, finish)", "frames/s", total,
          {{"width", size.first}, {"height", size.second}, {"simulated_s", spec.duration_s}});
  }
}

// The workloads of the peers' rows of worlds/PERFORMANCE.md ("Peers, side by
// side": the peers' figures and the ratios are there; none is in this program).
void RunPeers(Bench& b) {
  const double t60 = b.quick ? 2.0 : 60.0;
  auto row = [&](const std::string& name, const WorldSpec& spec) {
    std::vector<double> rt;
    b.repeat(
        [&] {
          rt.push_back(TimeMission(spec).realtime);
          return 0.0;
        },
        b.quick ? 3 : 3);
    rt.erase(rt.begin());
    b.add("peers", name, "x real time", rt,
          {{"N", spec.vehicles.size()},
           {"simulated_s", spec.duration_s},
           {"dt_s", spec.dt_s},
           {"controller_hz", spec.rates.controller_hz}});
  };
  row("1 vehicle hovering, 1 kHz (hover.yaml, baseline)", MissionSpec(b, 1, t60));
  row("1 vehicle tracking a step, 1 kHz (hover.yaml, baseline)",
      MissionSpec(b, 1, t60, {"vehicles.0.controller.commands=[{time: 1, position: [1, 0.5, 1.5]}]"}));
  row("4 vehicles on the circle, 1 kHz", MissionSpec(b, 4, t60));
  row("10 vehicles on the circle, 1 kHz", MissionSpec(b, 10, t60));
  const std::vector<std::string> at240 = {"dt=0.004166666666666667", "rates.sensor=48", "rates.controller=48",
                                          "rates.log=48", "rates.collision=48"};
  row("1 vehicle hovering, 240 Hz physics, 48 Hz control", MissionSpec(b, 1, t60, at240));
  row("10 vehicles on the circle, 240 Hz physics, 48 Hz control", MissionSpec(b, 10, t60, at240));
  const long long steps = b.quick ? 6000 : 60000;
  b.add("peers", "bare Bullet, 4 free boxes, 4 rotor forces + yaw torque, 1 kHz", "steps/s",
        b.repeat([&] { return PhysicsStepsPerSecond(4, steps, false); }), {{"N", 4}, {"steps", steps}});
}

// -------------------------------------------------- your own controller

// Env and VecEnv (worlds/sim/env.h): n copies of hover.yaml at a 1 kHz
// controller rate, flown at rotor_thrusts by an altitude hold computed here
// (in C++: the Python-driven figure is worlds/tools/env_bench.py's), in
// vehicle-steps per second on all cores; and what one Env::step costs over
// the native Simulation::step of the same vehicle flying its own law.
void RunEnv(Bench& b) {
  const std::vector<std::string> at1k = {"rates.controller=1000", "rates.sensor=1000", "duration=3600"};
  const WorldSpec spec = ParseScenario(b.read_world("hover.yaml"), "bench:env", at1k);
  const long long steps = b.quick ? 500 : 5000;
  auto hold = [](const double* o, double* a, size_t n) {
    for (size_t k = 0; k < n; ++k) {
      const double z = o[kObservationSize * k + 2], vz = o[kObservationSize * k + 5];
      const double t = 0.5 * 9.81 / 4 + 0.5 * (2.0 * (1.0 - z) - vz) / 4;
      for (int j = 0; j < 4; ++j) a[4 * k + j] = t;
    }
  };
  EnvOptions eo;
  eo.level = ActionLevel::kRotorThrusts;
  for (int threads : {1, Cores()}) {
    const int n = 64;
    VecEnv vec(spec, n, eo, 1, threads);
    std::vector<double> obs(n * vec.observation_size()), act(n * vec.action_size());
    std::vector<uint8_t> te(n), tr(n);
    vec.reset(1, obs.data());
    b.add("env", "VecEnv, 64 x hover at 1 kHz, rotor_thrusts, " + std::to_string(vec.threads()) + " thread(s)",
          "veh-steps/s", b.repeat([&] {
            const auto t0 = Clock::now();
            for (long long s = 0; s < steps; ++s) {
              hold(obs.data(), act.data(), n);
              vec.step(act.data(), act.size(), obs.data(), te.data(), tr.data());
            }
            return n * steps / Seconds(t0);
          }),
          {{"copies", n}, {"threads", vec.threads()}, {"steps", steps}});
  }
  // Env::step against Simulation::step: hover_pd flies both (the Env at
  // builtin, so that only the stepping differs), one physics step each.
  const long long k = b.quick ? 2000 : 20000;
  std::vector<double> over;
  b.repeat([&] {
    Simulation sim(spec);
    auto t0 = Clock::now();
    for (long long s = 0; s < k; ++s) sim.step();
    const double native = Seconds(t0) / k;
    EnvOptions builtin;
    builtin.level = ActionLevel::kBuiltin;
    Env env(spec, builtin);
    std::vector<double> o(env.observation_size());
    t0 = Clock::now();
    for (long long s = 0; s < k; ++s) {
      env.step(nullptr, 0);
      env.observation(o.data());
    }
    over.push_back(1e6 * (Seconds(t0) / k - native));
    return 0.0;
  });
  over.erase(over.begin());
  b.add("env", "Env::step + observation over Simulation::step, 1 vehicle", "us/step", over, {{"steps", k}});
}

// ------------------------------------------------ a sweep mission's setup

// The thesis's two sweeps as one grid (the targets' table of
// worlds/PERFORMANCE.md): circle_pillar.yaml, 360 failure phases x {75%, 80%}
// loss x the 4 inner/outer pairs = 2880 missions, each flown until 10 s after
// its failure. `phases` < 360 spreads
// fewer phases over the same circle (the --quick stand-in).
SweepDefinition ThesisGrid(const Bench& b, int phases) {
  SweepDefinition d;
  d.world_path = b.worlds_dir + "/circle_pillar.yaml";
  d.world_text = b.read_world("circle_pillar.yaml");
  d.theta_rad = ParseThetaList("-3.14159:3.14159:" + std::to_string(phases));
  d.severity = ParseSeverityList("0.75,0.8");
  d.combos = ParseCombos("all");
  d.after_failure_s = 10.0;
  return d;
}

// What a sweep mission pays before its first step, part by part, against its
// flight: missions spread evenly over the thesis grid, each set up and flown
// as a sweep worker does (RunPoint: PointSpec, Simulation, run to 10 s after
// the failure). The first mission with an adaptive law is also the process's
// first look-up of the dead-zones' hover noise (the in-process table is empty
// unless an earlier section designed an adaptive law: this section runs
// before `laws`), as a sweep worker's first adaptive mission is: from the
// disk cache, or flown (about 1 s) if the cache is cold or off.
// The latest change to an entry of the disk cache's folder (min() if
// none); an entry changed by a look-up means the look-up missed, flew, stored.
fs::file_time_type LatestCacheWrite() {
  fs::file_time_type latest = fs::file_time_type::min();
  const std::string dir = engine::CacheDir();
  std::error_code ec;
  if (dir.empty()) return latest;
  for (auto it = fs::directory_iterator(dir, ec); !ec && it != fs::directory_iterator(); it.increment(ec))
    latest = std::max(latest, it->last_write_time(ec));
  return latest;
}

void RunSetup(Bench& b) {
  const SweepDefinition d = ThesisGrid(b, 360);
  const int k = b.quick ? 4 : 16;
  std::printf(
      "| setup     | %d missions of the 2880 (phases, both losses, the 4 pairs), each set up and flown as a "
      "sweep worker does\n",
      k);
  std::vector<double> parse, build, room, rest, flight, share, noise;
  std::map<std::string, std::vector<double>> loops;  // per mission, by inner law
  double first_noise = NAN;
  long long first_index = -1;
  const bool cache_on = !engine::CacheDir().empty();
  bool stored = false;  // the first look-up wrote the disk cache: it missed and flew the hover
  for (int m = 0; m < k; ++m) {
    // Spread over the phases, both losses and the 4 pairs (DecodePoint: phase, loss, pair, fastest first).
    const long long theta = (113LL * m) % 360, severity = (m / 4) % 2, combo = m % 4;
    const long long index = theta + 360 * (severity + 2 * combo);
    const SweepPoint p = DecodePoint(d, index);
    auto t0 = Clock::now();
    const WorldSpec spec = PointSpec(d, p);
    const double parse_s = Seconds(t0);
    SetupProfile sp;
    const fs::file_time_type cache_before = first_index < 0 ? LatestCacheWrite() : fs::file_time_type::min();
    t0 = Clock::now();
    Simulation sim(spec, &sp);
    double build_s = Seconds(t0);
    RunOptions ro;
    ro.stop_after_failure_s = d.after_failure_s;
    ro.scenario_path = d.world_path;
    t0 = Clock::now();
    sim.run(ro);
    const double flight_s = Seconds(t0);
    if (sp.hover_noise_s > 0 && first_index < 0) {
      // The process's first look-up (disk cache, or the hover flown): once per
      // worker, not per mission; reported on its own, left out of the rest.
      first_noise = sp.hover_noise_s;
      first_index = index;
      build_s -= sp.hover_noise_s;
      stored = LatestCacheWrite() > cache_before;
    } else if (sp.hover_noise_s > 0) {
      noise.push_back(1e3 * sp.hover_noise_s);
    }
    parse.push_back(1e3 * parse_s);
    build.push_back(1e3 * build_s);
    room.push_back(1e3 * sp.room_s);
    loops[spec.vehicles.front().controller.inner.law].push_back(1e3 * sp.loops_s);
    rest.push_back(1e3 * (build_s - sp.room_s - sp.loops_s - (first_index == index ? 0.0 : sp.hover_noise_s)));
    flight.push_back(1e3 * flight_s);
    share.push_back(100.0 * (parse_s + build_s) / (parse_s + build_s + flight_s));
  }
  const json ex = {
      {"missions_sampled", k}, {"grid_missions", d.size()}, {"after_failure_s", d.after_failure_s}, {"vehicles", 4}};
  b.add("setup", "parse: PointSpec (YAML + grid overrides)", "ms/mission", parse, ex);
  b.add("setup", "construction: Simulation(spec), all of it", "ms/mission", build, ex);
  b.add("setup", "  room: floor, walls, pillar in Bullet and FCL", "ms/mission", room, ex);
  for (const auto& [law, v] : loops)
    b.add("setup", "  inner loops: 4 x " + law + " (CARE, Lyapunov, matrices)", "ms/mission", v, ex);
  if (!noise.empty()) b.add("setup", "  dead-zone hover noise, in-process table", "ms/mission", noise, ex);
  b.add("setup", "  rest: Bullet world, bodies, FCL shapes, rotors, schedule", "ms/mission", rest, ex);
  b.add("setup", "flight: steps to 10 s after the failure, summary", "ms/mission", flight, ex);
  b.add("setup", "setup share of a mission: (parse + construction) / all", "%", share, ex);
  if (first_index >= 0) {
    const char* source = !cache_on ? "flown (disk cache off)" : stored ? "flown (disk cache cold)" : "disk cache";
    b.add("setup", std::string("dead-zone hover noise, first in a process: ") + source, "ms", {1e3 * first_noise},
          {{"grid_index", first_index}, {"source", source}});
  }
}

// ----------------------------------------- child processes of this binary

// This executable, to run its own commands as child processes.
std::string SelfExe() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string() : p.string();
}

// Runs this binary with `args` and waits; its stdout goes to `log` (its
// stderr, the command's progress, to the terminal). Returns the exit status
// (-1: it did not start or was killed) and its wall time in *wall_s.
int RunSelf(const std::vector<std::string>& args, const std::string& log, double* wall_s) {
  std::vector<std::string> argv = {SelfExe()};
  argv.insert(argv.end(), args.begin(), args.end());
  std::fflush(stdout);  // what this process printed comes before the child's progress
  std::fflush(stderr);
  const auto t0 = Clock::now();
  engine::ChildProcess child;
  try {
    child = engine::StartProcess(argv, log, false, engine::ChildStderr::kInherited);
  } catch (const std::exception&) {
    return -1;
  }
  const int status = engine::WaitProcessStatus(child);
  *wall_s = Seconds(t0);
  return status != -1 && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// A fresh temporary folder of this bench run.
fs::path TempDir(const std::string& what) {
  const fs::path dir = fs::temp_directory_path() / ("raven_bench_" + what + "_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// The targets' first row (worlds/PERFORMANCE.md): the thesis's two sweeps,
// 2880 missions on all cores, the command a user types (a child process: its start, the grid, the
// workers, regions.png). Minutes: one measured run, no warm-up. --quick
// flies 4 of the 360 phases (32 missions) and extrapolates.
void RunSweep2880(Bench& b) {
  const int phases = b.quick ? 4 : 360;
  const SweepDefinition d = ThesisGrid(b, phases);
  const int jobs = Cores();
  const fs::path dir = TempDir("sweep2880");
  const std::vector<std::string> args = {"sweep",           d.world_path,
                                         "--theta-fail",    "-3.14159:3.14159:" + std::to_string(phases),
                                         "--loss",          "0.75,0.8",
                                         "--combos",        "all",
                                         "--jobs",          std::to_string(jobs),
                                         "--after-failure", "10",
                                         "--out",           (dir / "sweep").string()};
  std::string cmd = "raven";
  for (const auto& a : args) cmd += " " + a;
  std::printf("| sweep2880 | running %lld missions on %d workers (%s): progress below\n", d.size(), jobs,
              b.quick ? "--quick: 4 of the 360 phases" : "minutes");
  std::fflush(stdout);
  double wall = 0;
  const int code = RunSelf(args, (dir / "stdout.txt").string(), &wall);
  json sj;
  try {
    std::ifstream in(dir / "sweep" / "summary.json");
    in >> sj;
  } catch (const std::exception&) {
    sj = json();
  }
  fs::remove_all(dir);
  if (code != 0 || !sj.is_object() || !sj.contains("ran_now")) {
    std::printf("| sweep2880 | skipped: `%s` exited with %d\n", cmd.c_str(), code);
    b.skipped.push_back("sweep2880: the sweep exited with " + std::to_string(code));
    return;
  }
  const long long ran = sj["ran_now"].get<long long>();
  const json ex = {{"missions", ran},
                   {"jobs", jobs},
                   {"after_failure_s", 10},
                   {"phases", phases},
                   {"failed_missions", sj.value("failed", 0LL)},
                   {"sweep_wall_s", sj.value("wall_s", 0.0)},
                   {"command", cmd},
                   {"extrapolated", b.quick}};
  const std::string label = std::to_string(ran) + " missions, " + std::to_string(jobs) + " workers";
  b.add("sweep2880", "thesis grid, " + label + ", command wall", "s", {wall}, ex);
  b.add("sweep2880", "thesis grid, " + label, "missions/s", {ran / wall}, ex);
  // Simulated over wall seconds of the missions (the sweep's own figure): the
  // real-time factor the whole machine reaches on this grid.
  b.add("sweep2880", "thesis grid, " + label + ", simulated/wall", "x real time", {sj.value("realtime_factor", 0.0)},
        ex);
  b.add("sweep2880", "thesis grid, " + label + ", fixed cost (command wall - sweep's)", "s",
        {std::max(1e-9, wall - sj.value("wall_s", wall))}, ex);
  // The extrapolation scales the missions' own time (the sweep's wall_s) and
  // keeps the command's fixed cost (start, grid, regions.png) once.
  const double missions_s = sj.value("wall_s", wall);
  if (b.quick)
    b.add("sweep2880", "thesis grid, 2880 missions, extrapolated from " + std::to_string(ran), "s",
          {(wall - missions_s) + 2880.0 * missions_s / ran}, ex);
}

// The targets' `raven plot` row: the figures of a 30 s, 3-vehicle run
// (default.yaml, the flight-test mission), drawn by gnuplot; each a child
// process, as the user runs it (--quick: one, without the warm-up).
void RunPlot(Bench& b) {
  if (render::FindExecutable("gnuplot").empty()) {
    std::printf("| plot      | skipped: gnuplot is not on PATH\n");
    b.skipped.push_back("plot: gnuplot is not on PATH");
    return;
  }
  const std::string world = b.worlds_dir + "/default.yaml";
  b.read_world("default.yaml");
  const fs::path dir = TempDir("plot");
  double wall = 0;
  const std::string run_dir = (dir / "run").string();
  const int code =
      RunSelf({"run", world, "--set", "duration=30", "--out", run_dir, "-q"}, (dir / "run.txt").string(), &wall);
  if (code != 0) {
    fs::remove_all(dir);
    std::printf("| plot      | skipped: raven run %s exited with %d\n", world.c_str(), code);
    b.skipped.push_back("plot: raven run exited with " + std::to_string(code));
    return;
  }
  int files = 0, failed = 0;
  auto once = [&] {
    const fs::path out = dir / "plots";
    fs::remove_all(out);
    double w = 0;
    if (RunSelf({"plot", run_dir, "--out", out.string()}, (dir / "plot.txt").string(), &w) != 0) ++failed;
    files = 0;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(out, ec))
      if (e.path().extension() == ".png" || e.path().extension() == ".svg") ++files;
    return w;
  };
  // --quick: one plot, no warm-up (each is seconds of gnuplot).
  const std::vector<double> s = b.quick ? std::vector<double>{once()} : b.repeat(once);
  fs::remove_all(dir);
  if (failed) {
    std::printf("| plot      | skipped: raven plot failed %d times\n", failed);
    b.skipped.push_back("plot: raven plot failed");
    return;
  }
  b.add("plot", "raven plot of a 30 s, 3-vehicle run (default.yaml)", "s", s,
        {{"simulated_s", 30}, {"vehicles", 3}, {"files", files}, {"world", "default.yaml"}});
}

const std::vector<std::string> kSections = {"physics", "mission", "parts", "setup", "laws",      "dynamics", "sweep",
                                            "memory",  "render",  "peers", "env",   "sweep2880", "plot"};
// The sections a run without --only leaves out under --quick (minutes of work, or child processes).
const std::vector<std::string> kFullOnly = {"sweep2880", "plot"};

// --only's sections (none: all), --reps and --out's folder, or one error line.
std::vector<std::string> CheckBenchArgs(const BenchArgs& a) {
  std::vector<std::string> only;
  if (!a.only.empty()) {
    std::stringstream ss(a.only);
    for (std::string s; std::getline(ss, s, ',');) {
      if (std::find(kSections.begin(), kSections.end(), s) == kSections.end())
        Fail("--only: unknown section '" + s +
                 "' (physics, mission, parts, setup, laws, dynamics, sweep, memory, render, peers, env, sweep2880, "
                 "plot)",
             2);
      only.push_back(s);
    }
  }
  if (a.reps < 1 || a.reps > 100) Fail("--reps: must be between 1 and 100", 2);
  if (!a.out.empty()) {
    const fs::path parent = fs::absolute(a.out).parent_path();
    std::error_code ec;
    if (!fs::is_directory(parent, ec)) Fail("--out: folder " + parent.string() + " does not exist", 2);
  }
  return only;
}

// The run's first line (build, date, cores, load) and the table's head.
void PrintBenchHeader(const BenchArgs& a, const Bench& b, const std::string& date, const std::string& load0) {
  std::printf(
      "raven bench%s: build %s, %s, %d cores, load average %s; median of %d after a warm-up; one thread "
      "unless stated\n",
      a.quick ? " --quick" : "", BuildHash(), date.c_str(), Cores(), load0.c_str(), b.reps);
  std::printf("| %-9s | %-58s | %12s | %12s | %12s | %-14s | %5s |\n", "section", "figure", "median", "min", "max",
              "unit", "load1");
  std::printf(
      "|-----------|------------------------------------------------------------|--------------|-----"
      "---------|--------------|----------------|-------|\n");
}

// The cost of each dynamics (vehicles/dynamics.h): the full step of the
// four-vehicle circle mission under bullet, nonlinear and linear, per
// vehicle step.
void RunDynamics(Bench& b) {
  for (vehicles::Dynamics d : {vehicles::Dynamics::Bullet, vehicles::Dynamics::Nonlinear, vehicles::Dynamics::Linear}) {
    const int n = 4;
    const WorldSpec spec =
        MissionSpec(b, n, b.quick ? 1.0 : 15.0, {std::string("dynamics=") + vehicles::DynamicsName(d)});
    const std::vector<double> sps = b.repeat([&] { return TimeMission(spec).steps_per_s; });
    std::vector<double> us;
    for (double s : sps) us.push_back(1e6 / (s * n));
    b.add("dynamics", std::string("full step per vehicle, ") + vehicles::DynamicsName(d) + ", N=4 on the circle",
          "us/veh-step", us, {{"N", n}, {"dynamics", vehicles::DynamicsName(d)}, {"simulated_s", spec.duration_s}});
  }
}

// Runs the wanted sections in order; returns the wall time of each [s].
json RunSections(Bench& b, const std::vector<std::string>& only) {
  auto want = [&](const std::string& s) {
    if (only.empty()) return !(b.quick && std::find(kFullOnly.begin(), kFullOnly.end(), s) != kFullOnly.end());
    return std::find(only.begin(), only.end(), s) != only.end();
  };
  json section_s = json::object();
  auto section = [&](const std::string& name, const std::function<void()>& run, bool also = false) {
    if (!want(name) && !also) return;
    const auto ts = Clock::now();
    run();
    section_s[name] = Seconds(ts);
  };
  section(
      "physics", [&] { RunPhysics(b); }, want("mission"));  // the ratio needs it
  section("mission", [&] { RunMissions(b); });
  section("parts", [&] {
    RunParts(b, 4);
    RunParts(b, 64);
  });
  section("setup", [&] { RunSetup(b); });  // before laws: its first adaptive mission finds the hover table empty
  section("laws", [&] { RunLaws(b); });
  section("dynamics", [&] { RunDynamics(b); });
  section("sweep", [&] { RunSweeps(b); });
  section("memory", [&] { RunMemory(b); });
  section("render", [&] { RunRender(b); });
  section("peers", [&] { RunPeers(b); });
  section("env", [&] { RunEnv(b); });
  section("plot", [&] { RunPlot(b); });
  section("sweep2880", [&] { RunSweep2880(b); });
  return section_s;
}

// The targets of worlds/PERFORMANCE.md, each read off the figures; printed, and returned for the JSON.
json CheckTargets(const Bench& b) {
  json targets = json::array();
  auto target = [&](const std::string& name, const Figure* f, double goal, bool above) {
    if (!f) return;
    const double v = f->median();
    const bool met = above ? v >= goal : v <= goal;
    targets.push_back({{"target", name},
                       {"figure", f->section + ": " + f->name},
                       {"median", v},
                       {"goal", goal},
                       {"at_least", above},
                       {"met", met}});
    std::printf("target %-48s %10.4g (goal %s %g): %s\n", name.c_str(), v, above ? ">=" : "<=", goal,
                met ? "met" : ("missed by a factor " + std::to_string(above ? goal / v : v / goal)).c_str());
  };
  // The targets of worlds/PERFORMANCE.md.
  target("pillar mission, 4 vehicles, 1 kHz, x real time",
         b.find("mission", "real-time factor, circle_pillar.yaml as written (4 veh.)"), 500, true);
  target("full step / physics-only step, 4 vehicles", b.find("ratio", "full step / physics-only step, N=4"), 1.3,
         false);
  target("full step / physics-only step, 64 vehicles", b.find("ratio", "full step / physics-only step, N=64"), 1.5,
         false);
  target("64 vehicles, 1 kHz, x real time", b.find("mission", "real-time factor, N=64 on the circle"), 25, true);
  const Figure* m64 = nullptr;
  for (const auto& f : b.figures)
    if (f.section == "memory" && f.name.rfind("peak RSS, 64-vehicle", 0) == 0) m64 = &f;
  target("peak RSS of a 64-vehicle mission [MB]", m64, 200, false);
  const Figure* sweep = nullptr;
  for (const auto& f : b.figures)
    if (f.section == "sweep2880" &&
        f.name.find(b.quick ? ", extrapolated from " : ", command wall") != std::string::npos)
      sweep = &f;  // the whole command's wall time; under --quick its extrapolation to 2880
  target(b.quick ? "sweep of 2880 missions, all cores [s] (extrapolated)" : "sweep of 2880 missions, all cores [s]",
         sweep, 60, false);
  target("raven plot, 30 s, 3 vehicles [s]", b.find("plot", "raven plot of a 30 s, 3-vehicle run (default.yaml)"), 2,
         false);
  return targets;
}

// What --out's JSON records besides the figures: when, where and how long.
struct BenchRun {
  std::string date, load0, load1;
  double wall = 0;
  json section_s, targets;
};

void WriteBenchJson(const BenchArgs& a, const Bench& b, const BenchRun& r) {
  json j;
  j["raven_bench"] = 1;
  j["build"] = BuildHash();
  j["date"] = r.date;
  j["quick"] = a.quick;
  j["cores"] = Cores();
  j["repetitions"] = b.reps;
  j["loadavg_start"] = r.load0;
  j["loadavg_end"] = r.load1;
  j["wall_s"] = r.wall;
  j["section_wall_s"] = r.section_s;
  j["figures"] = json::array();
  for (const auto& f : b.figures)
    j["figures"].push_back({{"section", f.section},
                            {"name", f.name},
                            {"unit", f.unit},
                            {"median", f.median()},
                            {"min", f.min()},
                            {"max", f.max()},
                            {"samples", f.samples},
                            {"load1", f.load1},
                            {"params", f.extra}});
  j["targets"] = r.targets;
  j["skipped"] = b.skipped;
  try {
    engine::WriteJsonAtomic(a.out, j);
  } catch (const std::exception&) {
    Fail("--out: cannot write " + a.out, 1);
  }
  std::printf("wrote %s\n", a.out.c_str());
}

}  // namespace

void RunBench(const BenchArgs& a) {
  const std::vector<std::string> only = CheckBenchArgs(a);
  Bench b;
  b.quick = a.quick;
  b.reps = a.reps;
  b.worlds_dir = a.worlds.empty() ? BuiltinWorldsDir() : a.worlds;
  b.read_world("circle_pillar.yaml");
  b.read_world("hover.yaml");

  BenchRun r;
  const std::time_t now = std::time(nullptr);
  char date[32];
  std::strftime(date, sizeof date, "%Y-%m-%d %H:%M:%S UTC", std::gmtime(&now));
  r.date = date;
  r.load0 = LoadText();
  PrintBenchHeader(a, b, r.date, r.load0);
  const auto t0 = Clock::now();
  r.section_s = RunSections(b, only);
  r.wall = Seconds(t0);
  std::printf("wall time per section:");
  for (const auto& [k, v] : r.section_s.items()) std::printf(" %s %.1f s", k.c_str(), v.get<double>());
  std::printf("\n");
  r.load1 = LoadText();
  std::printf("load average at the end %s; %.1f s in all\n", r.load1.c_str(), r.wall);
  r.targets = CheckTargets(b);
  if (!a.out.empty()) WriteBenchJson(a, b, r);
}

}  // namespace raven::worlds
