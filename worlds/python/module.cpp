// _raven: the compiled half of the `raven` Python module (pybind11), over
// the libraries the command line uses: raven_scenario's LoadScenario and
// ParseScenario, raven_sim's Simulation::run, raven_experiments' RunCompare
// and RunSweep. The pure-Python half (raven/__init__.py) turns what these
// return into dicts, numpy arrays and pandas DataFrames.
//
// Errors: a ScenarioError (bad scenario, bad --set, "file:line:col: error:
// ...") becomes raven.ScenarioError, a ValueError, with the same one line;
// std::invalid_argument (the sweep's axis parsers) a ValueError;
// std::runtime_error a RuntimeError. A run the watchdog stopped is no error:
// its summary says "status": "numerical_fault", as summary.json does.
//
// The simulations run without the GIL; every few thousand physics steps the
// run takes it back for a moment to see whether Ctrl-C was pressed, and a
// KeyboardInterrupt ends the run (a sweep's threads cannot be stopped that
// way: it runs to its end).
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "engine/log.h"
#include "worlds/experiments/compare.h"
#include "worlds/experiments/sweep.h"
#include "worlds/scenario/scenario.h"
#include "worlds/sim/env.h"
#include "worlds/sim/simulation.h"
#include "vehicles/inner_loop.h"

namespace py = pybind11;

namespace raven::worlds {
namespace {

// Thrown by an observer when Python has a KeyboardInterrupt (or another
// signal handler's exception) pending; the run unwinds and it is re-raised.
struct Interrupted {};

// An observer that checks for Python's signals every kEvery physics steps.
std::function<void(const Simulation&)> InterruptCheck() {
  constexpr long long kEvery = 5000;
  return [n = 0LL](const Simulation&) mutable {
    if (++n % kEvery) return;
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) throw Interrupted{};
  };
}

// Runs `f` without the GIL; an interruption is re-raised as the pending Python exception.
template <typename F>
auto WithoutGil(F&& f) -> decltype(f()) {
  bool interrupted = false;
  decltype(f()) result{};
  {
    py::gil_scoped_release nogil;
    try {
      result = f();
    } catch (const Interrupted&) {
      interrupted = true;
    }
  }
  if (interrupted) throw py::error_already_set();
  return result;
}

// A scenario parsed and checked as `raven validate` checks it: its inner
// loops are designed too (a design that fails is a ScenarioError now, not
// when the run starts).
WorldSpec Checked(WorldSpec spec) {
  const Simulation compiled(spec);
  return spec;
}

// A seed from Python: None keeps the scenario's; a negative one is refused.
void ApplySeed(WorldSpec* spec, const std::optional<long long>& seed) {
  if (!seed) return;
  if (*seed < 0) throw py::value_error("seed: must be a whole number >= 0, got " + std::to_string(*seed));
  spec->seed = static_cast<uint64_t>(*seed);
}

// What one run gives Python: the time series' columns and rows (one numpy
// array, rows x columns) and summary.json's text.
struct RunOutput {
  std::vector<std::string> columns;
  py::array_t<double> rows;
  std::string summary_json;
};

// The output folder is made writable or the call is refused before it
// flies (RuntimeError, the command line's words). Its lock is the writer's
// own, held for the call (Simulation::run, RunCompare, RunSweep take it):
// two threads writing one folder refuse each other as two processes do.
// A path from Python may hold a NUL, where the system's call would cut it
// (a folder named by the text before it): refused, the NUL shown as \x00
// (a message is a C string too).
void RefuseNul(const std::string& s, const std::string& what) {
  if (s.find('\0') == std::string::npos) return;
  std::string shown;
  for (const char c : s.substr(0, 80)) shown += c == '\0' ? std::string("\\x00") : std::string(1, c);
  throw py::value_error(what + ": '" + shown + "' holds a NUL byte, which no file name can");
}

void TakeOutDir(const std::string& out_dir) {
  RefuseNul(out_dir, "out");
  if (out_dir.empty()) return;
  const std::string bad = engine::CheckWritableDir(out_dir, "out");
  if (!bad.empty()) throw std::runtime_error(bad);
}

RunOutput RunSpec(const WorldSpec& spec, const std::string& out_dir, bool progress) {
  TakeOutDir(out_dir);
  struct Flown {
    std::vector<std::string> columns;
    std::vector<double> values;
    RunSummary summary;
  };
  const Flown flown = WithoutGil([&] {
    Flown f;
    Simulation sim(spec);
    f.columns = sim.log_columns();
    RunOptions opts;
    opts.out_dir = out_dir;
    opts.progress = progress;
    opts.observer = InterruptCheck();
    opts.on_row = [&f](const std::vector<double>& row) { f.values.insert(f.values.end(), row.begin(), row.end()); };
    f.summary = sim.run(opts);
    return f;
  });
  RunOutput out;
  out.columns = flown.columns;
  const py::ssize_t ncols = static_cast<py::ssize_t>(flown.columns.size());
  const py::ssize_t nrows = ncols ? static_cast<py::ssize_t>(flown.values.size()) / ncols : 0;
  out.rows = py::array_t<double>({nrows, ncols});
  std::copy(flown.values.begin(), flown.values.end(), out.rows.mutable_data());
  out.summary_json = flown.summary.to_json().dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  return out;
}

// What a comparison gives Python: the labels, the table as compare.csv and
// compare.md have it, and every run's summary.json text.
struct CompareOutput {
  std::string scenario;
  std::vector<std::string> labels;
  int vehicle = 0;
  std::string csv, markdown;
  std::vector<std::string> summaries_json;
};

// A user's controller in a comparison: its name (its row's label), level
// and one callable per vehicle (kept alive by the Python caller).
using UserLaws = std::vector<std::tuple<std::string, std::string, std::vector<py::object>>>;
// In a sweep: its name, level and one prototype, copied for every vehicle of every mission.
using SweepLaws = std::vector<std::tuple<std::string, std::string, py::object>>;
ControllerFn PythonController(PyObject* fn, std::string name);

CompareOutput Compare(const std::string& world, const std::vector<std::string>& inner,
                      const std::vector<std::string>& outer, const std::vector<std::string>& sets,
                      std::optional<long long> seed, const std::string& out_dir, bool progress,
                      const UserLaws& user = {}) {
  CompareOptions co;
  for (const auto& [name, level, fns] : user) {
    CompareOptions::UserController uc;
    uc.level = ParseActionLevel(level);
    const std::vector<py::object>* callables = &fns;
    uc.make = [callables, name = name](int i) {
      if (i >= static_cast<int>(callables->size()))
        throw std::out_of_range("controller " + name + ": no callable for vehicle " + std::to_string(i));
      return PythonController((*callables)[i].ptr(), name + "/" + std::to_string(i));
    };
    co.controllers[name] = uc;
  }
  RefuseNul(world, "world");
  if (inner.empty()) throw py::value_error("inner: give at least one inner loop");
  // Each run has its folder, named for its loop, as on the command line.
  for (size_t i = 0; i < inner.size(); ++i)
    for (size_t k = 0; k < i; ++k)
      if (inner[i] == inner[k])
        throw py::value_error("inner: '" + inner[i] +
                              "' is listed twice (each loop is flown once, into a folder named for it)");
  for (size_t i = 0; i < outer.size(); ++i)
    for (size_t k = 0; k < i; ++k)
      if (outer[i] == outer[k])
        throw py::value_error("outer: '" + outer[i] +
                              "' is listed twice (each loop is flown once, into a folder named for it)");
  for (const std::string& o : outer)
    if (o != "baseline" && o != "adaptive")
      throw py::value_error("outer: unknown outer loop '" + o + "' (known: baseline, adaptive)");
  if (seed && *seed < 0) throw py::value_error("seed: must be a whole number >= 0, got " + std::to_string(*seed));
  co.inner = inner;
  co.outer = outer;
  co.sets = sets;
  co.seed = seed ? *seed : -1;
  TakeOutDir(out_dir);
  co.out_dir = out_dir;
  co.progress = progress;
  co.make_observer = [](size_t, const WorldSpec&, const std::string&) { return InterruptCheck(); };
  const CompareResult r = WithoutGil([&] { return RunCompare(world, co); });
  CompareOutput out;
  out.scenario = r.scenario;
  out.labels = r.labels;
  out.vehicle = r.vehicle;
  out.csv = CompareCsv(r);
  out.markdown = CompareMarkdown(r);
  for (const RunSummary& s : r.runs)
    out.summaries_json.push_back(s.to_json().dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
  return out;
}

// A sweep's definition from the command line's texts, parsed by the same
// parsers (a bad one is a ValueError with the option's message).
SweepDefinition SweepDefinitionFor(const std::string& world, const std::string& theta, const std::string& severity,
                                   const std::string& combos, const std::vector<std::string>& sets, int seeds,
                                   long long seed, double after_failure_s,
                                   const std::vector<std::string>& user_names = {}) {
  RefuseNul(world, "world");
  SweepDefinition d;
  d.world_path = world;
  d.world_text = ReadScenarioFile(world);  // the loader's own reading, limits included
  if (!theta.empty()) d.theta_rad = ParseThetaList(theta);
  if (!severity.empty()) d.severity = ParseSeverityList(severity);
  if (!combos.empty()) d.combos = ParseCombos(combos, user_names);
  for (const std::string& s : sets) d.sets.push_back(ParseSetAxis(s));
  if (seeds < 1) throw py::value_error("seeds: must be at least 1, got " + std::to_string(seeds));
  if (seed < 0) throw py::value_error("seed: must be a whole number >= 0, got " + std::to_string(seed));
  if (!(after_failure_s > 0) || !(after_failure_s <= 3600.0))
    throw py::value_error("after_failure: must be more than 0 s and at most 3600 s (the longest mission)");
  d.seeds = seeds;
  d.seed = static_cast<uint64_t>(seed);
  d.after_failure_s = after_failure_s;
  return d;
}

py::dict Sweep(const std::string& world, const std::string& theta, const std::string& severity,
               const std::string& combos, const std::vector<std::string>& sets, int seeds, long long seed,
               double after_failure_s, int jobs, const std::string& out_dir, bool resume, bool progress, bool plots,
               const SweepLaws& user) {
  std::vector<std::string> names;
  for (const auto& [name, level, prototype] : user) names.push_back(name);
  SweepDefinition d = SweepDefinitionFor(world, theta, severity, combos, sets, seeds, seed, after_failure_s, names);
  for (const auto& [name, level, prototype] : user) {
    UserController uc;
    uc.level = ParseActionLevel(level);
    // A fresh copy of the prototype per vehicle and mission (missions fly
    // in forked worker processes, where the copy is made), released under
    // the GIL.
    PyObject* proto = prototype.ptr();
    uc.make = [proto, name = name](int i) -> ControllerFn {
      std::shared_ptr<PyObject> fn;
      {
        py::gil_scoped_acquire gil;
        py::object copy = py::module_::import("copy").attr("deepcopy")(py::reinterpret_borrow<py::object>(proto));
        fn = std::shared_ptr<PyObject>(copy.release().ptr(), [](PyObject* o) {
          py::gil_scoped_acquire g;
          Py_DECREF(o);
        });
      }
      ControllerFn call = PythonController(fn.get(), name + "/" + std::to_string(i));
      return [fn, call](const ControllerInput& in) { return call(in); };
    };
    d.controllers[name] = uc;
  }
  if (jobs < 0) throw py::value_error("jobs: must be at least 1 (or 0: all cores), got " + std::to_string(jobs));
  if (out_dir.empty()) throw py::value_error("out: a sweep needs a folder");
  RefuseNul(out_dir, "out");
  SweepOptions o;
  o.out_dir = out_dir;
  o.jobs = jobs;
  o.resume = resume;
  o.progress = progress;
  o.plots = plots;
  const SweepResult r = WithoutGil([&] { return RunSweep(d, o); });
  py::dict out;
  out["total"] = r.total;
  out["ran"] = r.ran;
  out["reused"] = r.reused;
  out["failed"] = r.failed;
  out["failures"] = r.failures;
  out["wall_s"] = r.wall_s;
  out["simulated_s"] = r.simulated_s;
  out["regions_markdown"] = r.regions_md;
  out["status"] = r.status;
  out["plots"] = r.plot;
  out["plot_error"] = r.plot_error;
  out["columns"] = RunColumns(d);
  return out;
}

// The parts of a WorldSpec Python reads.
void BindScenario(py::module_& m) {
  py::class_<WorldSpec>(m, "WorldSpec", "A parsed and checked scenario (the C++ WorldSpec).")
      .def_readonly("name", &WorldSpec::name)
      .def_property_readonly("source", [](const WorldSpec& w) { return w.origin.source; })
      .def_property_readonly(
          "text", [](const WorldSpec& w) { return w.origin.text; }, "The scenario's YAML as read (before overrides).")
      .def_property_readonly("content_hash", [](const WorldSpec& w) { return w.origin.content_hash; })
      .def_property_readonly(
          "overrides", [](const WorldSpec& w) { return w.origin.overrides; },
          "The key=value overrides applied, in order.")
      .def_readonly(
          "warnings", &WorldSpec::warnings,
          "What will not fly as it reads, one 'file:line:col: warning: field: ...' line each (raven validate's).")
      .def_readonly("duration_s", &WorldSpec::duration_s)
      .def_readonly("dt_s", &WorldSpec::dt_s)
      .def_property_readonly("seed", [](const WorldSpec& w) { return w.seed; })
      .def_property_readonly("log_hz", [](const WorldSpec& w) { return w.rates.log_hz; })
      .def_property_readonly("vehicles",
                             [](const WorldSpec& w) {
                               std::vector<std::string> names;
                               for (const auto& v : w.vehicles) names.push_back(v.name);
                               return names;
                             })
      .def_property_readonly("controller_hz", [](const WorldSpec& w) { return w.rates.controller_hz; })
      .def_property_readonly("max_thrust_N",
                             [](const WorldSpec& w) {
                               std::vector<double> t;  // one rotor's limit, per vehicle [N]
                               for (const auto& v : w.vehicles)
                                 t.push_back(v.params.max_thrust_N(w.physics.gravity_mps2));
                               return t;
                             })
      .def_property_readonly("formation", [](const WorldSpec& w) { return w.formation.enabled; })
      .def_property_readonly("failures", [](const WorldSpec& w) { return w.failures.size(); })
      .def_property_readonly("room_size",
                             [](const WorldSpec& w) {
                               return std::vector<double>{w.room.size_m.x(), w.room.size_m.y(), w.room.size_m.z()};
                             })
      // The obstacles seen from above, as the plots draw them: a box by the
      // circle through its corners.
      .def_property_readonly("obstacles", [](const WorldSpec& w) {
        py::list out;
        for (const ObstacleSpec& o : w.obstacles) {
          py::dict d;
          d["type"] = o.type;
          d["name"] = o.name;
          d["centre"] = std::vector<double>{o.position_m.x(), o.position_m.y()};
          d["radius"] = o.type == "box" ? 0.5 * o.size_m.head<2>().norm() : o.radius_m;
          out.append(d);
        }
        return out;
      });
}

// --- Your own controller: Env, VecEnv, and Python callables flown by run and compare.

// A user's controller failed inside a run (it raised, or returned something
// that is not 4 finite numbers): the run unwinds and this becomes
// raven.ControllerError with the message.
struct ControllerFailed : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// One vehicle's observation (env.h's layout) from what a controller reads.
py::array_t<double> ObservationOf(const ControllerInput& in) {
  py::array_t<double> a(kObservationSize);
  double* o = a.mutable_data();
  Eigen::Vector3d::Map(o) = in.meas.p_W;
  Eigen::Vector3d::Map(o + 3) = in.meas.v_W;
  Eigen::Vector3d::Map(o + 6) = in.meas.rpy;
  Eigen::Vector3d::Map(o + 9) = in.meas.w_B;
  Eigen::Vector4d::Map(o + 12) = in.command;
  Eigen::Vector2d::Map(o + 16) = in.command_v_W;
  return a;
}

// A Python callable obs -> 4 numbers as a controller of vehicle `name`. The
// callable is borrowed: its owner (the Python caller) keeps it alive for the
// run, and no reference is taken or dropped without the GIL.
ControllerFn PythonController(PyObject* fn, std::string name) {
  return [fn, name](const ControllerInput& in) -> vehicles::Vec4 {
    py::gil_scoped_acquire gil;
    char when[64];
    std::snprintf(when, sizeof when, " at t = %.6g s", in.t_s);
    std::string what;
    try {
      py::object r = py::reinterpret_borrow<py::object>(fn)(ObservationOf(in));
      py::array_t<double> a;
      bool numbers = (py::isinstance<py::array>(r) || py::isinstance<py::sequence>(r)) && !py::isinstance<py::str>(r) &&
                     !py::isinstance<py::bytes>(r);
      if (numbers) {
        a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(r);
        if (!a) {
          PyErr_Clear();
          numbers = false;
        }
      }
      if (!numbers) {
        what = "returned " + std::string(py::str(py::type::of(r).attr("__name__"))) +
               ", not 4 numbers (a list, tuple or numpy array)";
      } else if (a.size() != kActionSize) {
        what = "returned " + std::to_string(a.size()) + " numbers, not 4";
      } else {
        vehicles::Vec4 u(a.data()[0], a.data()[1], a.data()[2], a.data()[3]);
        if (!u.allFinite())
          what = "returned a non-finite action";
        else
          return u;
      }
    } catch (py::error_already_set& e) {
      what = std::string("raised ") + e.what();
    }
    throw ControllerFailed("controller of vehicle " + name + when + ": " + what);
  };
}

// An action from Python: any array-like of numbers, flattened; a clear
// error for anything else (a string, None, a ragged list).
std::vector<double> ActionFrom(const py::handle& action, const char* what) {
  if (action.is_none() || py::isinstance<py::str>(action) || py::isinstance<py::bytes>(action))
    throw py::type_error(std::string(what) + ": expected an array of numbers, got " +
                         std::string(py::str(py::type::of(action).attr("__name__"))));
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(action);
  if (!a) {
    PyErr_Clear();
    throw py::type_error(std::string(what) + ": expected an array of numbers, got " +
                         std::string(py::str(py::type::of(action).attr("__name__"))));
  }
  return std::vector<double>(a.data(), a.data() + a.size());
}

py::array_t<double> EnvObservation(const Env& e) {
  py::array_t<double> a({static_cast<py::ssize_t>(e.num_flown()), static_cast<py::ssize_t>(kObservationSize)});
  e.observation(a.mutable_data());
  return a;
}

py::array_t<double> Matrix(const Eigen::MatrixXd& M) {
  py::array_t<double> a({static_cast<py::ssize_t>(M.rows()), static_cast<py::ssize_t>(M.cols())});
  for (Eigen::Index i = 0; i < M.rows(); ++i)
    for (Eigen::Index j = 0; j < M.cols(); ++j) a.mutable_at(i, j) = M(i, j);
  return a;
}

py::array_t<double> Vector(const Eigen::VectorXd& v) {
  py::array_t<double> a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.data(), v.data() + v.size(), a.mutable_data());
  return a;
}

// The design of vehicle i's inner loop, for a law re-implemented outside
// Raven (the baseline: U = (m g + u1, u2, u3, c u4), u = K_x x_law).
py::dict Design(const Simulation& sim, int i) {
  if (i < 0 || i >= sim.num_vehicles()) throw py::index_error("vehicle " + std::to_string(i) + " does not exist");
  const vehicles::InnerLoopModel* m = sim.inner_model(i);
  if (!m) throw py::value_error("vehicle " + std::to_string(i) + " flies hover_pd: no designed inner loop");
  py::dict d;
  d["law"] = m->config.law;
  d["K_x"] = Matrix(m->model.K_x);
  d["dT"] = m->dT;
  d["predictive"] = m->predictive;
  d["p"] = m->p;
  d["n_w"] = m->n_w;
  d["delay_s"] = m->delay_s;
  d["Phi"] = Matrix(m->Phi);
  d["Gam"] = Matrix(m->Gam);
  d["Gam_r"] = Matrix(m->Gam_r);
  d["Phi_p"] = Matrix(m->Phi_p);
  d["G_u"] = Matrix(m->G_u);
  d["G_r"] = Matrix(m->G_r);
  d["mass_kg"] = m->rotors.params.mass_kg;
  d["g_mps2"] = m->rotors.g_mps2;
  d["drag_torque_ratio_m"] = m->rotors.params.drag_torque_ratio_m;
  d["max_thrust_N"] = m->rotors.max_thrust_N;
  d["saturation"] = m->rotors.saturation;
  d["calibration_s"] = m->config.calibration_s;
  d["command_velocity"] = m->config.feed_forward.velocity;
  return d;
}

// Vehicle i's inner-loop state (its start, for a re-implemented law).
py::dict LoopState(const Simulation& sim, int i) {
  const vehicles::InnerLoopState* s = sim.inner_state(i);
  if (!s) throw py::value_error("vehicle " + std::to_string(i) + " flies hover_pd: no inner-loop state");
  py::dict d;
  d["x"] = Vector(s->x);
  d["z"] = Vector(s->z);
  d["w_hat"] = Vector(s->w_hat);
  d["u_buf"] = Matrix(s->u_buf);
  d["k"] = s->k;
  d["int_xy_W"] = Vector(s->int_xy_W);
  d["trim_rpy"] = Vector(s->trim_rpy);
  return d;
}

// The true state of vehicle i: p_W, v_W, rpy, w_B, and the rotors'.
py::dict TrueState(const Simulation& sim, int i) {
  if (i < 0 || i >= sim.num_vehicles()) throw py::index_error("vehicle " + std::to_string(i) + " does not exist");
  const engine::BodyState b = sim.vehicle_state(i);
  py::dict d;
  d["p"] = Vector(b.p_WB);
  d["v"] = Vector(b.v_WB_W);
  d["rpy"] = Vector(vehicles::EulerZYX(b.q_WB));
  d["w_B"] = Vector(b.w_WB_B());
  d["q_wxyz"] = Vector(Eigen::Vector4d(b.q_WB.w(), b.q_WB.x(), b.q_WB.y(), b.q_WB.z()));
  d["thrust_N"] = Vector(sim.rotor_state(i).thrust_N);
  d["lambda"] = Vector(sim.rotor_state(i).lambda);
  d["command_N"] = Vector(sim.rotor_command(i));
  d["crashed"] = sim.crashed(i);
  d["down"] = sim.down(i);
  return d;
}

EnvOptions EnvOptionsFor(const std::string& level, const std::vector<int>& vehicles, bool end_on_crash,
                         bool end_on_down, bool end_on_collision) {
  EnvOptions o;
  o.level = ParseActionLevel(level);
  o.vehicles = vehicles;
  o.end_on_crash = end_on_crash;
  o.end_on_down = end_on_down;
  o.end_on_collision = end_on_collision;
  return o;
}

void BindEnv(py::module_& m) {
  py::class_<Env>(m, "Env", "A scenario stepped one controller period at a time (worlds/sim/env.h).")
      .def(py::init([](const WorldSpec& spec, const std::string& level, const std::vector<int>& vehicles,
                       bool end_on_crash, bool end_on_down, bool end_on_collision) {
             return std::make_unique<Env>(spec,
                                          EnvOptionsFor(level, vehicles, end_on_crash, end_on_down, end_on_collision));
           }),
           py::arg("spec"), py::arg("level"), py::arg("vehicles"), py::arg("end_on_crash"), py::arg("end_on_down"),
           py::arg("end_on_collision"))
      .def(
          "reset",
          [](Env& e, std::optional<long long> seed) {
            if (seed && *seed < 0)
              throw py::value_error("seed: must be a whole number >= 0, got " + std::to_string(*seed));
            e.reset(seed ? std::optional<uint64_t>(static_cast<uint64_t>(*seed)) : std::nullopt);
            return EnvObservation(e);
          },
          py::arg("seed"))
      .def(
          "step",
          [](Env& e, py::handle action) {
            const std::vector<double> a = ActionFrom(action, "action");
            e.step(a.data(), a.size());
            return py::make_tuple(EnvObservation(e), e.terminated(), e.truncated());
          },
          py::arg("action"))
      .def("observation", &EnvObservation)
      .def("fail", &Env::fail, py::arg("vehicle"), py::arg("rotor"), py::arg("lam"), py::arg("ramp_s") = 0.0)
      .def_property_readonly("time_s", [](const Env& e) { return e.sim().time_s(); })
      .def_property_readonly("steps", [](const Env& e) { return e.sim().steps(); })
      .def_property_readonly("state_hash", [](const Env& e) { return e.sim().state_hash(); })
      .def_property_readonly("termination", &Env::termination)
      .def_property_readonly("terminated", &Env::terminated)
      .def_property_readonly("truncated", &Env::truncated)
      .def_property_readonly("flown", &Env::flown)
      .def_property_readonly("seed", &Env::seed)
      .def_property_readonly("events",
                             [](const Env& e) {
                               py::list l;
                               for (const Event& ev : e.sim().events())
                                 l.append(py::make_tuple(ev.t_s, ev.vehicle, ev.kind, ev.detail));
                               return l;
                             })
      .def("true_states",
           [](const Env& e) {
             // The flown vehicles' true p_W, v_W, rpy, w_B: a row of 12 each.
             py::array_t<double> a({static_cast<py::ssize_t>(e.num_flown()), static_cast<py::ssize_t>(12)});
             double* o = a.mutable_data();
             for (int i : e.flown()) {
               const engine::BodyState b = e.sim().vehicle_state(i);
               Eigen::Vector3d::Map(o) = b.p_WB;
               Eigen::Vector3d::Map(o + 3) = b.v_WB_W;
               Eigen::Vector3d::Map(o + 6) = vehicles::EulerZYX(b.q_WB);
               Eigen::Vector3d::Map(o + 9) = b.w_WB_B();
               o += 12;
             }
             return a;
           })
      .def(
          "hold",
          [](Env& e, py::handle action, long long periods) {
            // `periods` steps with one action, in C++ (what Env.step costs without Python).
            const std::vector<double> a = ActionFrom(action, "action");
            for (long long k = 0; k < periods && !e.terminated() && !e.truncated(); ++k) e.step(a.data(), a.size());
            return EnvObservation(e);
          },
          py::arg("action"), py::arg("periods"))
      .def(
          "true_state", [](const Env& e, int i) { return TrueState(e.sim(), i); }, py::arg("vehicle"))
      .def(
          "design", [](const Env& e, int i) { return Design(e.sim(), i); }, py::arg("vehicle"))
      .def(
          "loop_state", [](const Env& e, int i) { return LoopState(e.sim(), i); }, py::arg("vehicle"));
}

void BindVecEnv(py::module_& m) {
  py::class_<VecEnv>(m, "VecEnv", "n copies of a scenario stepped together on threads (worlds/sim/env.h).")
      .def(py::init([](const WorldSpec& spec, int n, const std::string& level, const std::vector<int>& vehicles,
                       long long seed, int threads, bool end_on_crash, bool end_on_down, bool end_on_collision) {
             if (seed < 0) throw py::value_error("seed: must be a whole number >= 0, got " + std::to_string(seed));
             const EnvOptions o = EnvOptionsFor(level, vehicles, end_on_crash, end_on_down, end_on_collision);
             py::gil_scoped_release nogil;
             return std::make_unique<VecEnv>(spec, n, o, static_cast<uint64_t>(seed), threads);
           }),
           py::arg("spec"), py::arg("n"), py::arg("level"), py::arg("vehicles"), py::arg("seed"), py::arg("threads"),
           py::arg("end_on_crash"), py::arg("end_on_down"), py::arg("end_on_collision"))
      .def(
          "reset",
          [](VecEnv& v, long long seed) {
            if (seed < 0) throw py::value_error("seed: must be a whole number >= 0, got " + std::to_string(seed));
            const py::ssize_t nv = static_cast<py::ssize_t>(v.observation_size() / kObservationSize);
            py::array_t<double> obs(
                {static_cast<py::ssize_t>(v.size()), nv, static_cast<py::ssize_t>(kObservationSize)});
            double* o = obs.mutable_data();
            {
              py::gil_scoped_release nogil;
              v.reset(static_cast<uint64_t>(seed), o);
            }
            return obs;
          },
          py::arg("seed"))
      .def(
          "step",
          [](VecEnv& v, py::handle actions) {
            const std::vector<double> a = ActionFrom(actions, "actions");
            const py::ssize_t n = v.size();
            const py::ssize_t nv = static_cast<py::ssize_t>(v.observation_size() / kObservationSize);
            py::array_t<double> obs({n, nv, static_cast<py::ssize_t>(kObservationSize)});
            py::array_t<bool> term(n), trunc(n);
            double* o = obs.mutable_data();
            auto* te = reinterpret_cast<uint8_t*>(term.mutable_data());
            auto* tr = reinterpret_cast<uint8_t*>(trunc.mutable_data());
            {
              py::gil_scoped_release nogil;
              v.step(a.data(), a.size(), o, te, tr);
            }
            return py::make_tuple(obs, term, trunc);
          },
          py::arg("actions"))
      .def("final_observation",
           [](const VecEnv& v, int k) {
             const std::vector<double>& f = v.final_observation(k);
             py::array_t<double> a(
                 {static_cast<py::ssize_t>(f.size() / kObservationSize), static_cast<py::ssize_t>(kObservationSize)});
             std::copy(f.begin(), f.end(), a.mutable_data());
             return a;
           })
      .def("final_termination", &VecEnv::final_termination)
      .def("state_hash", [](VecEnv& v, int k) { return v.env(k).sim().state_hash(); })
      .def("time_s", [](VecEnv& v, int k) { return v.env(k).sim().time_s(); })
      .def("true_state", [](VecEnv& v, int k, int i) { return TrueState(v.env(k).sim(), i); })
      .def_property_readonly("n", &VecEnv::size)
      .def_property_readonly("threads", &VecEnv::threads);
}

void BindRunWith(py::module_& m) {
  // A scenario flown by run() with Python controllers: [(vehicle, level, callable)].
  m.def(
      "run_with",
      [](const WorldSpec& spec, const std::vector<std::tuple<int, std::string, py::object>>& controllers,
         const std::string& out_dir) {
        TakeOutDir(out_dir);
        for (const auto& c : controllers)
          if (std::get<0>(c) < 0 || std::get<0>(c) >= static_cast<int>(spec.vehicles.size()))
            throw py::index_error("vehicle " + std::to_string(std::get<0>(c)) + " does not exist");
        {
          struct Flown {
            std::vector<std::string> columns;
            std::vector<double> values;
            RunSummary summary;
          };
          Simulation sim(spec);
          for (const auto& [i, level, fn] : controllers)
            sim.set_controller(i, ParseActionLevel(level), PythonController(fn.ptr(), spec.vehicles[i].name));
          const Flown f = WithoutGil([&] {
            Flown fl;
            fl.columns = sim.log_columns();
            RunOptions opts;
            opts.out_dir = out_dir;
            opts.observer = InterruptCheck();
            opts.on_row = [&fl](const std::vector<double>& row) {
              fl.values.insert(fl.values.end(), row.begin(), row.end());
            };
            fl.summary = sim.run(opts);
            return fl;
          });
          const py::ssize_t ncols = static_cast<py::ssize_t>(f.columns.size());
          py::array_t<double> rows({ncols ? static_cast<py::ssize_t>(f.values.size()) / ncols : 0, ncols});
          std::copy(f.values.begin(), f.values.end(), rows.mutable_data());
          return py::make_tuple(f.columns, rows,
                                f.summary.to_json().dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
        }
      },
      py::arg("spec"), py::arg("controllers"), py::arg("out_dir"),
      "Simulation(spec).run() with vehicles flown by Python callables obs -> action.");
}

}  // namespace
}  // namespace raven::worlds

PYBIND11_MODULE(_raven, m) {
  using namespace raven::worlds;
  m.doc() = "Raven's libraries (the compiled half of the raven module; use `import raven`).";
  py::register_exception<ScenarioError>(m, "ScenarioError", PyExc_ValueError);
  BindScenario(m);
  py::register_exception<ControllerFailed>(m, "ControllerError", PyExc_RuntimeError);
  BindEnv(m);
  BindVecEnv(m);
  BindRunWith(m);

  m.def(
      "load",
      [](const std::string& path, const std::vector<std::string>& sets, std::optional<long long> seed) {
        RefuseNul(path, "path");
        WorldSpec spec = LoadScenario(path, sets);
        ApplySeed(&spec, seed);
        return Checked(std::move(spec));
      },
      py::arg("path"), py::arg("sets"), py::arg("seed"),
      "LoadScenario(path, sets) with the seed set, checked as `raven validate` checks it.");
  m.def(
      "parse",
      [](const std::string& text, const std::string& source, const std::vector<std::string>& sets,
         std::optional<long long> seed) {
        WorldSpec spec = ParseScenario(text, source, sets);
        ApplySeed(&spec, seed);
        return Checked(std::move(spec));
      },
      py::arg("text"), py::arg("source"), py::arg("sets"), py::arg("seed"),
      "ParseScenario(text, source, sets) with the seed set, checked as `raven validate` checks it.");
  m.def(
      "run",
      [](const WorldSpec& spec, const std::string& out_dir, bool progress) {
        const RunOutput r = RunSpec(spec, out_dir, progress);
        return py::make_tuple(r.columns, r.rows, r.summary_json);
      },
      py::arg("spec"), py::arg("out_dir"), py::arg("progress"),
      "Simulation(spec).run(): (columns, rows as a 2-D array, summary.json's text). out_dir '' writes nothing.");
  m.def(
      "compare",
      [](const std::string& world, const std::vector<std::string>& inner, const std::vector<std::string>& outer,
         const std::vector<std::string>& sets, std::optional<long long> seed, const std::string& out_dir, bool progress,
         const UserLaws& user) {
        const CompareOutput r = Compare(world, inner, outer, sets, seed, out_dir, progress, user);
        py::dict d;
        d["scenario"] = r.scenario;
        d["labels"] = r.labels;
        d["vehicle"] = r.vehicle;
        d["csv"] = r.csv;
        d["markdown"] = r.markdown;
        d["summaries"] = r.summaries_json;
        return d;
      },
      py::arg("world"), py::arg("inner"), py::arg("outer"), py::arg("sets"), py::arg("seed"), py::arg("out_dir"),
      py::arg("progress"), py::arg("user") = UserLaws{},
      "RunCompare: the table as CompareCsv and CompareMarkdown give it, and each run's summary.");
  m.def("sweep", &Sweep, py::arg("world"), py::arg("theta"), py::arg("severity"), py::arg("combos"), py::arg("sets"),
        py::arg("seeds"), py::arg("seed"), py::arg("after_failure_s"), py::arg("jobs"), py::arg("out_dir"),
        py::arg("resume"), py::arg("progress"), py::arg("plots"), py::arg("user") = SweepLaws{},
        "RunSweep into out_dir (runs.csv, regions.csv, ...): the totals and runs.csv's columns.");
  m.def("build_hash", &BuildHash, "The build's git hash, as every summary records it.");
}
