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
#include "worlds/sim/simulation.h"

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

// One writer per output folder, as on the command line:
// the folder is made writable and locked for the interpreter's life, or the
// run is refused before it flies (RuntimeError, the command line's words).
void TakeOutDir(const std::string& out_dir) {
  if (out_dir.empty()) return;
  std::string bad = engine::CheckWritableDir(out_dir, "out");
  if (bad.empty()) bad = engine::LockOutputDir(out_dir);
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
  out.summary_json = flown.summary.to_json().dump();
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

CompareOutput Compare(const std::string& world, const std::vector<std::string>& inner,
                      const std::vector<std::string>& outer, const std::vector<std::string>& sets,
                      std::optional<long long> seed, const std::string& out_dir, bool progress) {
  CompareOptions co;
  if (inner.empty()) throw py::value_error("inner: give at least one inner loop");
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
  for (const RunSummary& s : r.runs) out.summaries_json.push_back(s.to_json().dump());
  return out;
}


// A sweep's definition from the command line's texts, parsed by the same
// parsers (a bad one is a ValueError with the option's message).
SweepDefinition SweepDefinitionFor(const std::string& world, const std::string& theta, const std::string& severity,
                                   const std::string& combos, const std::vector<std::string>& sets, int seeds,
                                   long long seed, double after_failure_s) {
  SweepDefinition d;
  d.world_path = world;
  d.world_text = ReadScenarioFile(world);  // the loader's own reading, limits included
  if (!theta.empty()) d.theta_rad = ParseThetaList(theta);
  if (!severity.empty()) d.severity = ParseSeverityList(severity);
  if (!combos.empty()) d.combos = ParseCombos(combos);
  for (const std::string& s : sets) d.sets.push_back(ParseSetAxis(s));
  if (seeds < 1) throw py::value_error("seeds: must be at least 1, got " + std::to_string(seeds));
  if (seed < 0) throw py::value_error("seed: must be a whole number >= 0, got " + std::to_string(seed));
  if (!(after_failure_s > 0)) throw py::value_error("after_failure: must be > 0 s");
  d.seeds = seeds;
  d.seed = static_cast<uint64_t>(seed);
  d.after_failure_s = after_failure_s;
  return d;
}

py::dict Sweep(const std::string& world, const std::string& theta, const std::string& severity,
               const std::string& combos, const std::vector<std::string>& sets, int seeds, long long seed,
               double after_failure_s, int jobs, const std::string& out_dir, bool resume, bool progress, bool plots) {
  const SweepDefinition d = SweepDefinitionFor(world, theta, severity, combos, sets, seeds, seed, after_failure_s);
  if (jobs < 0) throw py::value_error("jobs: must be at least 1 (or 0: all cores), got " + std::to_string(jobs));
  if (out_dir.empty()) throw py::value_error("out: a sweep needs a folder");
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
      .def_readonly("source", &WorldSpec::source)
      .def_readonly("text", &WorldSpec::text, "The scenario's YAML as read (before overrides).")
      .def_readonly("content_hash", &WorldSpec::content_hash)
      .def_readonly("overrides", &WorldSpec::overrides, "The key=value overrides applied, in order.")
      .def_readonly("warnings", &WorldSpec::warnings,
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

}  // namespace
}  // namespace raven::worlds

PYBIND11_MODULE(_raven, m) {
  using namespace raven::worlds;
  m.doc() = "Raven's libraries (the compiled half of the raven module; use `import raven`).";
  py::register_exception<ScenarioError>(m, "ScenarioError", PyExc_ValueError);
  BindScenario(m);

  m.def(
      "load",
      [](const std::string& path, const std::vector<std::string>& sets, std::optional<long long> seed) {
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
         const std::vector<std::string>& sets, std::optional<long long> seed, const std::string& out_dir,
         bool progress) {
        const CompareOutput r = Compare(world, inner, outer, sets, seed, out_dir, progress);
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
      py::arg("progress"), "RunCompare: the table as CompareCsv and CompareMarkdown give it, and each run's summary.");
  m.def("sweep", &Sweep, py::arg("world"), py::arg("theta"), py::arg("severity"), py::arg("combos"), py::arg("sets"),
        py::arg("seeds"), py::arg("seed"), py::arg("after_failure_s"), py::arg("jobs"), py::arg("out_dir"),
        py::arg("resume"), py::arg("progress"), py::arg("plots"),
        "RunSweep into out_dir (runs.csv, regions.csv, ...): the totals and runs.csv's columns.");
  m.def("build_hash", &BuildHash, "The build's git hash, as every summary records it.");
}
