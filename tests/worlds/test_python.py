"""Tests of the raven Python module (worlds/python/).

ctest runs one class each (Python.Run, Python.Errors, Python.Compare,
Python.Sweep, Python.Readme, Python.Interrupt) with the module's build folder on
PYTHONPATH, RAVEN_BIN the `raven` binary and RAVEN_SOURCE_ROOT the tree.
What the module gives is checked against what the binary writes for the
same scenario, overrides and seed: the same libraries must give the same
figures, to the last digit the files carry.
"""

import csv
import io
import json
import math
import os
import re
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
import unittest

import numpy as np
import pandas as pd

import raven

ROOT = os.environ["RAVEN_SOURCE_ROOT"]
RAVEN_BIN = os.environ["RAVEN_BIN"]

# Summary keys that differ between two flights of one run: the wall time,
# the command line (the binary records its own; the module none) and the
# resolved scenario (a written run's only, and the module's runs write none).
VOLATILE = ("wall_s", "realtime_factor", "command", "scenario_resolved")


def world(name):
    return os.path.join(ROOT, "worlds", name)


def cli(*args):
    """Runs the raven binary; returns the finished process (text output)."""
    return subprocess.run([RAVEN_BIN, *args], capture_output=True, text=True, timeout=600)


def start_cli(*args):
    """Starts the raven binary in the background (it flies while Python does)."""
    return subprocess.Popen([RAVEN_BIN, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def finish(proc):
    out, err = proc.communicate(timeout=600)
    if proc.returncode != 0:
        raise AssertionError(f"raven exited {proc.returncode}: {err}")
    return out


def stable(summary):
    return {k: v for k, v in summary.items() if k not in VOLATILE}


def read_json(path):
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def read_text(path):
    with open(path, encoding="utf-8") as f:
        return f.read()


def csv_cell(x):
    """A number as timeseries.csv writes it (C++ ostream, precision 9: %.9g)."""
    return "nan" if math.isnan(x) else "%.9g" % x


class Run(unittest.TestCase):
    """A scenario loaded, flown and read back: the time series and the summary."""

    @classmethod
    def setUpClass(cls):
        # The whole default world (30 s, three vehicles, the failure), flown
        # by the module and, at the same time, by `raven run` with the same seed.
        cls.tmp = tempfile.TemporaryDirectory(prefix="raven_py_run_")
        cls.cli_out = os.path.join(cls.tmp.name, "cli")
        cls.seed = 5
        proc = start_cli("run", world("default.yaml"), "--seed", str(cls.seed), "--out", cls.cli_out, "-q")
        cls.scenario = raven.load(world("default.yaml"), seed=cls.seed)
        cls.flown = cls.scenario.run()
        finish(proc)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def cli_rows(self):
        with open(os.path.join(self.cli_out, "timeseries.csv"), encoding="utf-8") as f:
            return list(csv.reader(f))

    def test_the_default_world_gives_a_dataframe_with_the_time_series_columns_and_rows(self):
        df = self.flown.dataframe()
        self.assertIsInstance(df, pd.DataFrame)
        rows = self.cli_rows()
        self.assertEqual(list(df.columns), rows[0])
        self.assertEqual(len(df), len(rows) - 1)
        # One row at t = 0 and one per log period over the whole duration.
        self.assertEqual(len(df), round(self.scenario.duration_s * self.scenario.log_hz) + 1)
        self.assertEqual(df["t"].iloc[-1], self.flown.summary["simulated_s"])
        self.assertIn("d_min", df.columns)  # a formation world
        for v in self.scenario.vehicles:
            self.assertIn(v + ".lambda_hat", df.columns)

    def test_every_value_is_the_command_lines_for_the_same_seed(self):
        rows = self.cli_rows()
        values = self.flown.array
        self.assertEqual(values.shape, (len(rows) - 1, len(rows[0])))
        mismatches = [(r, c, rows[r + 1][c], csv_cell(values[r, c]))
                      for r in range(values.shape[0]) for c in range(values.shape[1])
                      if rows[r + 1][c].replace("-nan", "nan") != csv_cell(values[r, c])]
        self.assertEqual(mismatches[:5], [])

    def test_the_summary_is_the_command_lines_summary_json(self):
        cli_summary = read_json(os.path.join(self.cli_out, "summary.json"))
        self.assertIsInstance(self.flown.summary, dict)
        self.assertEqual(stable(self.flown.summary), stable(cli_summary))
        self.assertEqual(self.flown.state_hash, cli_summary["state_hash"])
        self.assertEqual(self.flown.summary["seed"], self.seed)
        self.assertTrue(self.flown.ok)
        # The swarm's figures of tables 6.1-6.4 are there.
        self.assertEqual(self.flown.summary["swarm"]["tracking_error"], cli_summary["swarm"]["tracking_error"])

    def test_the_time_series_as_numpy_arrays(self):
        ts = self.flown.timeseries
        self.assertEqual(list(ts), self.flown.columns)
        df = self.flown.dataframe()
        for name in ("t", "d_min", self.scenario.vehicles[0] + ".z"):
            self.assertIsInstance(ts[name], np.ndarray)
            self.assertEqual(ts[name].dtype, np.float64)
            np.testing.assert_array_equal(ts[name], df[name].to_numpy())
        pd.testing.assert_frame_equal(raven.to_dataframe(self.flown), df)

    def test_overrides_take_effect_as_the_command_lines_set(self):
        sets = ["duration=3", "vehicles.0.controller.type=mrac"]
        proc = start_cli("run", world("default.yaml"), "--seed", "2", *sum([["--set", s] for s in sets], []),
                         "--out", os.path.join(self.tmp.name, "set"), "-q")
        as_dict = raven.run(world("default.yaml"), set={"duration": 3, "vehicles.0.controller.type": "mrac"}, seed=2)
        as_list = raven.run(world("default.yaml"), set=sets, seed=2)
        finish(proc)
        cli_summary = read_json(os.path.join(self.tmp.name, "set", "summary.json"))
        self.assertEqual(as_dict.summary["overrides"], sets)
        self.assertEqual(as_dict.summary["simulated_s"], 3)
        self.assertEqual(len(as_dict.dataframe()), round(3 * self.scenario.log_hz) + 1)
        self.assertEqual(as_dict.state_hash, as_list.state_hash)
        self.assertEqual(stable(as_dict.summary), stable(cli_summary))
        # The controller override changed the flight: not the baseline's (once
        # the circle starts at 2 s; MRAC's dead-zone holds it still in the hover).
        baseline = raven.run(world("default.yaml"), set={"duration": 3}, seed=2)
        self.assertNotEqual(baseline.state_hash, as_dict.state_hash)

    def test_the_seed_is_the_runs(self):
        a = raven.run(world("default.yaml"), set={"duration": 1}, seed=11)
        b = raven.run(world("default.yaml"), set={"duration": 1}, seed=12)
        self.assertEqual((a.summary["seed"], b.summary["seed"]), (11, 12))
        self.assertNotEqual(a.state_hash, b.state_hash)  # the world has sensor noise
        again = raven.run(world("default.yaml"), set={"duration": 1}, seed=11)
        self.assertEqual(a.state_hash, again.state_hash)
        np.testing.assert_array_equal(a.array, again.array)

    def test_values_are_written_as_yaml(self):
        s = raven.load(world("default.yaml"), set={"collisions.dynamics": True, "room.size": [9, 9, 4.5],
                                                   "duration": 2})
        self.assertEqual(s.overrides, ["collisions.dynamics=true", "room.size=[9, 9, 4.5]", "duration=2"])
        self.assertEqual(s.duration_s, 2)

    def test_warnings_are_the_validators(self):
        yaw = "duration: 1\nvehicles:\n  - position: [0, 0, 1]\nfailures:\n  - {rotor: 3, loss: 0.6, time: 0.5}\n"
        s = raven.loads(yaw, source="yaw.yaml")
        self.assertEqual(len(s.warnings), 1)
        self.assertTrue(s.warnings[0].startswith("yaw.yaml:5:22: warning: failures.0.loss:"), s.warnings[0])
        self.assertEqual(raven.load(world("default.yaml")).warnings, [])

    def test_a_scenario_from_text_flies_as_the_file_does(self):
        text = read_text(world("hover.yaml"))
        from_text = raven.loads(text, source="hover-text.yaml", set={"duration": 1})
        from_file = raven.run(world("hover.yaml"), set={"duration": 1})
        self.assertEqual(from_text.source, "hover-text.yaml")
        self.assertEqual(from_text.run().state_hash, from_file.state_hash)

    def test_a_run_the_watchdog_stops_is_a_summary_not_an_exception(self):
        sets = {"duration": 1, "inject": [{"vehicle": 0, "time": 0.25, "into": "force"}]}
        out = os.path.join(self.tmp.name, "fault")
        p = cli("run", world("hover.yaml"), "--set", "duration=1", "--set",
                "inject=[{vehicle: 0, time: 0.25, into: force}]", "--out", out, "-q")
        self.assertEqual(p.returncode, 3, p.stderr)  # the command line's exit code for a fault
        r = raven.run(world("hover.yaml"), set=sets)
        self.assertFalse(r.ok)
        self.assertEqual(r.summary["status"], "numerical_fault")
        self.assertEqual(stable(r.summary), stable(read_json(os.path.join(out, "summary.json"))))
        # The time series ends with the row at the fault.
        self.assertEqual(r.array[-1, 0], r.summary["simulated_s"])
        self.assertLess(r.summary["simulated_s"], 1)

    def test_out_writes_the_files_raven_run_writes(self):
        out = os.path.join(self.tmp.name, "py_out")
        r = raven.run(world("hover.yaml"), set={"duration": 1}, out=out)
        self.assertEqual(stable(read_json(os.path.join(out, "summary.json"))), stable(r.summary))
        with open(os.path.join(out, "timeseries.csv"), encoding="utf-8") as f:
            rows = list(csv.reader(f))
        self.assertEqual(rows[0], r.columns)
        self.assertEqual(len(rows) - 1, r.array.shape[0])

    def test_a_folder_another_raven_is_writing_is_refused(self):
        """One writer per output folder, from Python as from the command line."""
        out = os.path.join(self.tmp.name, "py_busy")
        proc = start_cli("run", world("circle_pillar.yaml"), "-q", "--set", "duration=30", "--out", out)
        try:
            lock = os.path.join(out, ".raven.lock")
            for _ in range(600):  # the other raven takes the lock before it flies
                if os.path.exists(lock) and open(lock, encoding="utf-8").read().strip():
                    break
                time.sleep(0.01)
            with self.assertRaisesRegex(RuntimeError, "is being written by another raven"):
                raven.run(world("hover.yaml"), set={"duration": 1}, out=out)
            with self.assertRaisesRegex(RuntimeError, "is being written by another raven"):
                raven.compare(world("hover.yaml"), inner=["baseline"], set={"duration": 1}, out=out)
        finally:
            proc.kill()
            proc.wait()


class Errors(unittest.TestCase):
    """Bad input raises a Python exception with the command line's one line; the interpreter lives on."""

    def cli_error(self, *args):
        p = cli(*args)
        self.assertEqual(p.returncode, 2, p.stderr)
        lines = p.stderr.strip().splitlines()
        self.assertEqual(len(lines), 1, p.stderr)
        return lines[0]

    def test_a_bad_key_raises_the_located_message(self):
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "bad.yaml")
            with open(path, "w", encoding="utf-8") as f:
                f.write(read_text(world("hover.yaml")) + "\nduratoin: 3\n")
            expected = self.cli_error("validate", path)
            with self.assertRaises(raven.ScenarioError) as e:
                raven.load(path)
        self.assertIsInstance(e.exception, ValueError)
        self.assertEqual(str(e.exception), expected)
        self.assertRegex(str(e.exception), r"^.*bad\.yaml:\d+:\d+: error: .*duratoin")

    def test_a_bad_override_raises_the_command_lines_message(self):
        for key, value in (("formation.radius", -1), ("vehicles.7.mass", 1), ("duration", "[1, 2")):
            with self.subTest(key=key):
                expected = self.cli_error("validate", world("default.yaml"), "--set", f"{key}={value}")
                with self.assertRaises(raven.ScenarioError) as e:
                    raven.load(world("default.yaml"), set={key: value})
                self.assertEqual(str(e.exception), expected)

    def test_a_missing_file_raises(self):
        path = os.path.join(ROOT, "worlds", "no_such_world.yaml")
        expected = self.cli_error("validate", path)
        for call in (lambda: raven.load(path), lambda: raven.compare(path), lambda: raven.sweep(path)):
            with self.assertRaises(raven.ScenarioError) as e:
                call()
            self.assertEqual(str(e.exception), expected)

    def test_bad_arguments_raise_value_errors(self):
        default = world("default.yaml")
        # The sweep's axes are read by the command line's parsers, with their messages.
        expected = self.cli_error("sweep", world("circle_pillar.yaml"), "--theta-fail", "1:2", "--out",
                                  os.path.join(tempfile.gettempdir(), "raven_py_never"))
        with self.assertRaises(ValueError) as e:
            raven.sweep(world("circle_pillar.yaml"), theta_fail="1:2")
        self.assertEqual("raven: error: " + str(e.exception), expected)
        with self.assertRaisesRegex(ValueError, "outer: unknown outer loop 'sideways'"):
            raven.compare(default, inner=["baseline"], outer=["sideways"])
        with self.assertRaisesRegex(ValueError, "seed: must be a whole number >= 0"):
            raven.load(default, seed=-1)
        with self.assertRaises(TypeError):
            raven.load(default, seed=1.5)
        with self.assertRaises(ValueError):
            raven.sweep(world("circle_pillar.yaml"), theta_fail=[0.0], jobs=-1)
        # The loss axis has one name at a time (severity is the old one).
        with self.assertRaisesRegex(ValueError, "loss= or its old name severity="):
            raven.sweep(world("circle_pillar.yaml"), theta_fail=[0.0], loss=[0.5], severity=[0.5])

    def test_two_threads_writing_one_folder_are_one_writer_and_one_refusal(self):
        """The lock is each writer's own, not the process's: a second thread is refused."""
        import threading
        with tempfile.TemporaryDirectory(prefix="raven_py_threads_") as tmp:
            out = os.path.join(tmp, "one")
            results = {}
            started = threading.Event()

            def long_run():
                started.set()
                try:
                    results["long"] = raven.run(world("hover.yaml"), set={"duration": 600}, seed=10, out=out)
                except RuntimeError as e:
                    results["long"] = e

            t = threading.Thread(target=long_run)
            t.start()
            started.wait()
            partial = os.path.join(out, "timeseries.csv.partial")
            for _ in range(6000):  # the first thread holds the folder before it flies
                if os.path.exists(partial):
                    break
                time.sleep(0.01)
            with self.assertRaisesRegex(RuntimeError, "is being written by another raven"):
                raven.run(world("hover.yaml"), set={"duration": 0.5}, seed=11, out=out)
            t.join()
            self.assertNotIsInstance(results["long"], Exception)
            self.assertEqual(read_json(os.path.join(out, "summary.json"))["seed"], 10)
            # Released when the call returns: the folder is writable again.
            self.assertEqual(raven.run(world("hover.yaml"), set={"duration": 0.5}, seed=11, out=out).summary["seed"], 11)

    def test_a_nul_in_a_path_and_a_loop_listed_twice_are_refused_as_on_the_command_line(self):
        with tempfile.TemporaryDirectory(prefix="raven_py_nul_") as tmp:
            out = os.path.join(tmp, "before\0after")
            for call in (lambda: raven.run(world("hover.yaml"), set={"duration": 0.5}, out=out),
                         lambda: raven.compare(world("hover.yaml"), inner=["baseline"], set={"duration": 0.5}, out=out),
                         lambda: raven.sweep(world("circle_pillar.yaml"), theta_fail=[0.0], out=out)):
                with self.assertRaisesRegex(ValueError, r"out: '.*before\\x00after' holds a NUL byte"):
                    call()
            self.assertEqual(os.listdir(tmp), [], "no folder named by the text before the NUL")
        expected = self.cli_error("compare", world("hover.yaml"), "--inner", "baseline,baseline")
        with self.assertRaises(ValueError) as e:
            raven.compare(world("hover.yaml"), inner=["baseline", "baseline"], set={"duration": 0.5})
        self.assertIn("'baseline' is listed twice", str(e.exception))
        self.assertIn("'baseline' is listed twice", expected)

    def test_an_unknown_inner_loop_raises_a_scenario_error(self):
        with self.assertRaises(raven.ScenarioError) as e:
            raven.compare(world("hover.yaml"), inner=["baseline", "pid"])
        self.assertIn("pid", str(e.exception))
        self.assertEqual(len(str(e.exception).splitlines()), 1)
        # Nothing was flown, and the interpreter is fine: the next call works.
        self.assertTrue(raven.run(world("hover.yaml"), set={"duration": 0.5}).ok)


class Compare(unittest.TestCase):
    """raven.compare gives the table `raven compare` writes, as a DataFrame."""

    def compare_both(self, name, inner, outer, sets, seed):
        with tempfile.TemporaryDirectory(prefix="raven_py_compare_") as tmp:
            args = ["compare", world(name), "--inner", ",".join(inner), "--seed", str(seed), "--out", tmp, "-q"]
            if outer:
                args += ["--outer", ",".join(outer)]
            for k, v in sets.items():
                args += ["--set", f"{k}={v}"]
            proc = start_cli(*args)
            c = raven.compare(world(name), inner=inner, outer=outer, set=sets, seed=seed)
            finish(proc)
            files = {f: read_text(os.path.join(tmp, f)) for f in ("compare.csv", "compare.md")}
            summaries = {label: read_json(os.path.join(tmp, label.replace("/", "-"), "summary.json"))
                         for label in c.labels}
        return c, files, summaries

    def read_cli_csv(self, text):
        return pd.read_csv(io.StringIO(text), keep_default_na=False, na_values={"value": [""]},
                           dtype={c: str for c in ("run", "inner", "outer", "vehicle", "figure", "unit", "status", "note")})

    def test_the_four_combinations_of_the_pillar_mission(self):
        inner, outer = ["baseline", "mrac"], ["baseline", "adaptive"]
        c, files, summaries = self.compare_both("default.yaml", inner, outer, {"duration": 6}, seed=4)
        self.assertEqual(c.csv, files["compare.csv"])
        self.assertEqual(c.markdown, files["compare.md"])
        table = c.table
        self.assertIsInstance(table, pd.DataFrame)
        self.assertEqual(list(table.columns), files["compare.csv"].splitlines()[0].split(","))
        self.assertEqual(len(table), len(files["compare.csv"].splitlines()) - 1)
        pd.testing.assert_frame_equal(table, self.read_cli_csv(files["compare.csv"]))
        self.assertEqual(table["value"].dtype, np.float64)
        self.assertEqual(list(dict.fromkeys(table["run"])), [f"{i}/{o}" for i in inner for o in outer])
        self.assertEqual(set(table["outer"]), set(outer))
        for label in c.labels:
            self.assertEqual(stable(c.summaries[label]), stable(summaries[label]))
        # compare.md's layout: a row per run, a column per figure; the first run's errors are the unit.
        wide = c.wide()
        self.assertEqual(list(wide.index), c.labels)
        self.assertEqual(wide["tracking error (norm.)"].iloc[0], 1)
        self.assertEqual(wide["d_min"].dtype, np.float64)
        for label in c.labels:
            self.assertAlmostEqual(wide.loc[label, "d_min"], summaries[label]["swarm"]["d_min_m"], places=5)

    def test_a_single_vehicle_world_has_the_same_tidy_shape(self):
        inner = ["baseline", "mrac"]
        c, files, _ = self.compare_both("ch3_hover_failure.yaml", inner, [], {"duration": 4}, seed=1)
        self.assertEqual(c.csv, files["compare.csv"])
        table = c.table
        self.assertEqual(list(table.columns), ["run", "inner", "outer", "vehicle", "figure", "value", "unit",
                                               "status", "note"])
        pd.testing.assert_frame_equal(table, self.read_cli_csv(files["compare.csv"]))
        self.assertEqual(set(table["outer"]), {""})
        # A figure the run does not have is NaN with a reason, not a number.
        absent = table[table["status"] == "absent"]
        self.assertTrue(absent["value"].isna().all())
        self.assertTrue((absent["note"] != "").all())
        wide = c.wide()
        self.assertEqual(list(wide.index), inner)
        self.assertEqual(list(wide.columns), list(dict.fromkeys(table["figure"])))


class Sweep(unittest.TestCase):
    """raven.sweep gives the rows `raven sweep` writes to runs.csv, as a DataFrame."""

    def test_the_rows_are_the_command_lines(self):
        thetas, combos = [-2.06, -1.5], ["bi-bo", "ai-ao"]
        with tempfile.TemporaryDirectory(prefix="raven_py_sweep_") as tmp:
            cli_out = os.path.join(tmp, "cli")
            proc = start_cli("sweep", world("circle_pillar.yaml"), "--theta-fail", ",".join(map(str, thetas)),
                             "--combos", ",".join(combos), "--after-failure", "1", "--set", "delay=0,0.01",
                             "--jobs", "1", "--no-plot", "-q", "--out", cli_out)
            s = raven.sweep(world("circle_pillar.yaml"), theta_fail=np.array(thetas), combos=combos,
                            set={"delay": [0, 0.01]}, after_failure=1, jobs=1)
            finish(proc)
            runs_csv = read_text(os.path.join(cli_out, "runs.csv"))
            regions_csv = read_text(os.path.join(cli_out, "regions.csv"))
            cli_rows = pd.read_csv(os.path.join(cli_out, "runs.csv"),
                                   dtype={"combo": str, "status": str, "reason": str, "state_hash": str})
        self.assertIsNone(s.out)
        self.assertEqual(s.runs_csv, runs_csv)
        self.assertEqual(s.regions_csv, regions_csv)
        rows = s.rows
        self.assertIsInstance(rows, pd.DataFrame)
        self.assertEqual(len(rows), len(thetas) * len(combos) * 2)
        self.assertEqual((s.total, s.ran, s.failed), (len(rows), len(rows), 0))
        self.assertEqual(list(rows.columns), runs_csv.splitlines()[0].split(","))
        self.assertEqual(list(rows["index"]), list(range(len(rows))))
        pd.testing.assert_frame_equal(rows, cli_rows)
        self.assertEqual(sorted(set(rows["combo"])), sorted(combos))
        self.assertEqual(sorted(set(rows["set:delay"])), [0, 0.01])
        self.assertEqual(set(rows["status"]), {"ok"})
        self.assertIsInstance(s.regions, pd.DataFrame)
        self.assertGreater(len(s.regions), 0)

    def test_a_sweep_in_a_folder_resumes(self):
        with tempfile.TemporaryDirectory(prefix="raven_py_sweep_") as tmp:
            args = dict(theta_fail=[-2.06], combos="bi-bo", after_failure=0.5, jobs=1, out=tmp)
            first = raven.sweep(world("circle_pillar.yaml"), **args)
            again = raven.sweep(world("circle_pillar.yaml"), resume=True, **args)
            self.assertTrue(os.path.exists(os.path.join(tmp, "runs.csv")))
        self.assertEqual((first.ran, again.ran, again.reused), (1, 0, 1))
        pd.testing.assert_frame_equal(first.rows, again.rows)
        self.assertEqual(again.out, tmp)


class Readme(unittest.TestCase):
    """The README's example runs from the source root and prints `raven compare`'s table."""

    def test_the_example_prints_the_command_lines_table(self):
        readme = read_text(os.path.join(ROOT, "README.md"))
        section = readme[readme.index("\n## Python\n"):]
        code = section[section.index("```python\n") + len("```python\n"):]
        code = code[:code.index("```")]
        self.assertLessEqual(len(code.strip().splitlines()), 10)
        with tempfile.TemporaryDirectory(prefix="raven_py_readme_") as tmp:
            proc = start_cli("compare", world("default.yaml"), "--inner", "baseline,mrac", "--outer",
                             "baseline,adaptive", "--out", tmp, "-q")
            # Run where its relative paths hold (worlds/ is the source tree's), writing its figure there.
            here = os.path.join(tmp, "example")
            os.mkdir(here)
            os.symlink(os.path.join(ROOT, "worlds"), os.path.join(here, "worlds"))
            example = subprocess.run([sys.executable, "-c", code], cwd=here, capture_output=True, text=True,
                                     timeout=600)
            finish(proc)
            cli = pd.read_csv(os.path.join(tmp, "compare.csv"), keep_default_na=False, na_values={"value": [""]})
            self.assertEqual(example.returncode, 0, example.stderr)
            # The figure it saves: a PNG (its signature) of some size.
            with open(os.path.join(here, "compare.png"), "rb") as f:
                png = f.read()
            self.assertEqual(png[:8], b"\x89PNG\r\n\x1a\n")
            self.assertGreater(len(png), 50000)
        columns = ["tracking error (norm.)", "formation error (norm.)", "d_min", "departure radius",
                   "vehicle collisions", "obstacle collisions"]
        runs = list(dict.fromkeys(cli["run"]))
        expected = cli.pivot(index="run", columns="figure", values="value").loc[runs, columns].round(3).to_string()
        self.assertEqual(example.stdout.splitlines()[:len(expected.splitlines())], expected.splitlines())


class Plots(unittest.TestCase):
    """Run.plot(), Comparison.plot() and Sweep.plot() draw their figures with matplotlib, from the data."""

    def test_a_runs_figure_has_its_trajectories_room_pillar_and_d_min(self):
        run = raven.run(world("default.yaml"), set={"duration": 12})
        with tempfile.TemporaryDirectory(prefix="raven_py_plot_") as tmp:
            fig = run.plot(os.path.join(tmp, "run.png"))
            self.assertGreater(os.path.getsize(os.path.join(tmp, "run.png")), 30000)
        trajectories = fig.axes[0]
        # The room's rectangle and the pillar's circle, from the summary's scenario.
        self.assertEqual(len(trajectories.patches), 2)
        room, pillar = trajectories.patches
        self.assertEqual((room.get_width(), room.get_height()), (8.0, 8.0))
        self.assertEqual((tuple(pillar.center), pillar.radius), ((0.0, 0.0), 0.15))
        # The view holds every path with room to spare, within the room's walls.
        lo, hi = trajectories.get_xlim()
        for v in ("q1", "q2", "q3"):
            self.assertLess(lo, float(np.min(run.timeseries[v + ".x"])))
            self.assertGreater(hi, float(np.max(run.timeseries[v + ".x"])))
        self.assertGreaterEqual(lo, -4.25)
        d_min = [ax for ax in fig.axes if ax.get_ylabel() == "d_min [m]"]
        self.assertEqual(len(d_min), 1)
        ys = d_min[0].lines[0].get_ydata()
        self.assertAlmostEqual(float(np.nanmin(ys)), run.summary["swarm"]["d_min_m"], places=9)

    def test_a_comparisons_figure_has_a_panel_and_a_bar_per_run(self):
        c = raven.compare(world("default.yaml"), inner=["baseline"], outer=["baseline", "adaptive"],
                          set={"duration": 20})
        self.assertEqual(sorted(c.runs), sorted(c.labels))
        fig = c.plot()
        titles = [ax.get_title() for ax in fig.axes]
        for label in c.labels:
            self.assertTrue(any(t.startswith(label + "\n") for t in titles), titles)
        bars = [ax for ax in fig.axes if ax.get_title() == "d_min (larger: safer)"]
        self.assertEqual(len(bars), 1)
        heights = [p.get_height() for p in bars[0].patches]
        self.assertEqual(heights, [c.wide().loc[label, "d_min"] for label in c.labels])
        # The table's d_min is the summaries' to its 6 significant digits, and the failure split the runs.
        for label in c.labels:
            self.assertAlmostEqual(c.wide().loc[label, "d_min"], c.summaries[label]["swarm"]["d_min_m"], delta=1e-5)
        self.assertNotEqual(heights[0], heights[1])

    def test_a_sweeps_figure_has_a_curve_per_pair_and_every_mission_classed(self):
        s = raven.sweep(world("default.yaml"), theta_fail="-3.14159:3.14159:6", combos="bi-bo,ai-ao",
                        after_failure=3, jobs=2)
        fig = s.plot()
        d_min = [ax for ax in fig.axes if ax.get_ylabel() == "d_min [m]"][0]
        self.assertEqual([line.get_label() for line in d_min.lines], ["bi-bo", "ai-ao"])
        classes = fig.axes[2]
        self.assertEqual(sum(len(col.get_offsets()) for col in classes.collections), len(s.rows))


class Interrupt(unittest.TestCase):
    """Ctrl-C stops a run with KeyboardInterrupt, and the interpreter carries on."""

    def test_ctrl_c_stops_a_long_run(self):
        script = textwrap.dedent(f"""
            import raven, sys
            try:
                print("flying", flush=True)
                raven.run({world("default.yaml")!r}, set={{"duration": 3600}})
                print("finished")
            except KeyboardInterrupt:
                print("interrupted")
            print("still alive:", raven.run({world("hover.yaml")!r}, set={{"duration": 0.2}}).ok)
        """)
        p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.assertEqual(p.stdout.readline().strip(), "flying")
        try:
            p.wait(timeout=1.0)  # the run goes on: it has an hour to fly
        except subprocess.TimeoutExpired:
            pass
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=120)
        self.assertEqual(p.returncode, 0, err)
        self.assertEqual(out.split(), ["interrupted", "still", "alive:", "True"])


if __name__ == "__main__":
    unittest.main()


def flight(env, act, steps=None):
    """Steps an env to its end (or `steps`) with act(obs) -> action; the true positions and angles, per step."""
    obs, info = env.reset()
    rows = [info["true"][:, :9].copy()]
    n = 0
    while steps is None or n < steps:
        obs, _, terminated, truncated, info = env.step(act(obs))
        rows.append(info["true"][:, :9].copy())
        n += 1
        if terminated or truncated:
            break
    return np.array(rows), info


def baseline_controller(env):
    """examples/baseline_outside.py's law: Raven's baseline re-implemented from its design."""
    sys.path.insert(0, os.path.join(ROOT, "examples"))
    try:
        import baseline_outside
    finally:
        sys.path.pop(0)
    return baseline_outside.baseline(env)


class Env(unittest.TestCase):
    """raven.Env, raven.VecEnv, env.fail and Python controllers flown by fly and compare."""

    def test_builtin_env_flies_the_run(self):
        # Stepping an Env whose vehicles fly their own laws is the run: the same final state hash.
        env = raven.Env(world("ch3_hover_failure.yaml"), level="builtin", set={"duration": 6})
        _, info = flight(env, lambda obs: [])
        self.assertEqual(env.state_hash, raven.run(world("ch3_hover_failure.yaml"), set={"duration": 6}).state_hash)
        self.assertAlmostEqual(info["t"], 6.0, places=9)

    def test_baseline_reimplemented_reproduces_the_builtin_trajectory(self):
        # Delay (40 ms), noise, calibration and a rotor failure at 4 s: the law outside Raven, from its
        # design, flies the built-in baseline's trajectory.
        path = world("ch3_hover_failure.yaml")
        builtin, _ = flight(raven.Env(path, level="builtin"), lambda obs: [])
        env = raven.Env(path, level="collective_and_torques")
        law = [None]

        def act(obs):
            if law[0] is None:
                law[0] = baseline_controller(env)
            return [law[0](obs[0])]

        env.reset()
        ours, _ = flight(env, act)
        self.assertEqual(ours.shape, builtin.shape)
        err_p = np.abs(ours[:, 0, 0:3] - builtin[:, 0, 0:3]).max()
        err_a = np.abs(ours[:, 0, 6:9] - builtin[:, 0, 6:9]).max()
        print(f"\nbaseline outside Raven vs built in, {ours.shape[0]} steps: max |dp| {err_p:.3g} m, "
              f"max |d angle| {err_a:.3g} rad", file=sys.stderr)
        self.assertLessEqual(err_p, 1e-6)
        self.assertLessEqual(err_a, 1e-6)
        # Not a trivial flight: the failure moved the vehicle.
        self.assertGreater(np.abs(builtin[:, 0, 6:8]).max(), 0.05)

    def test_fail_while_flying_equals_the_scenario_failure(self):
        text = read_text(world("ch3_hover_failure.yaml"))
        without = text[:text.index("\nfailures:")] + "\n"
        scenario = raven.loads(text, source="ch3", set={"duration": 6})
        env = raven.Env(raven.loads(without, source="ch3_no_failure", set={"duration": 6}), level="builtin")
        env.reset()
        while env.time < 4.0 - 1e-9:
            env.step([])
        env.fail("q1", 1, 0.55)
        while not env.step([])[3]:
            pass
        self.assertEqual(env.state_hash, scenario.run().state_hash)
        self.assertNotEqual(env.state_hash, raven.loads(without, source="x", set={"duration": 6}).run().state_hash)
        self.assertIn("failure", [e[2] for e in env.events])

    def test_a_ramped_failure_while_flying_equals_the_scenarios_ramp(self):
        text = read_text(world("ch3_hover_failure.yaml"))
        without = text[:text.index("\nfailures:")] + "\n"
        env = raven.Env(raven.loads(without, source="ch3_no_failure", set={"duration": 7}), level="builtin")
        env.reset()
        while env.time < 4.0 - 1e-9:
            env.step([])
        env.fail(0, 1, 0.55, over_s=2.0)
        while not env.step([])[3]:
            pass
        ramp = raven.loads(text, source="ch3", set={"duration": 7, "failures.0.ramp": 2}).run()
        self.assertEqual(env.state_hash, ramp.state_hash)
        self.assertNotEqual(ramp.state_hash, raven.loads(text, source="ch3", set={"duration": 7}).run().state_hash)
        with self.assertRaises(ValueError):
            env.fail(0, 1, 0.5, over_s=-1)

    def test_vecenv_copies_are_serial_envs_on_1_and_2_threads(self):
        settings = {"duration": 0.3, "noise.position": 0.002, "noise.attitude": 0.003}
        n, seed, steps = 3, 5, 45  # past the duration (30 steps): every copy resets once

        def act(obs):  # rotor thrusts from the measured height, the same law for every copy
            z, vz = obs[..., 2], obs[..., 5]
            t = 0.5 * 9.81 / 4 + 0.5 * (2.0 * (1.0 - z) - 1.0 * vz) / 4
            return np.repeat(t[..., None], 4, axis=-1)

        serial = []
        for k in range(n):
            env = raven.Env(world("hover.yaml"), level="rotor_thrusts", set=settings)
            obs, _ = env.reset(seed=seed + k)
            rows = [obs]
            for _ in range(steps):
                obs, _, term, trunc, _ = env.step(act(obs))
                if term or trunc:
                    obs, _ = env.reset(seed=seed + k + n)
                rows.append(obs)
            serial.append(np.array(rows))
        self.assertFalse(np.array_equal(serial[0], serial[1]))  # the seeds matter
        for threads in (1, 2):
            vec = raven.VecEnv(world("hover.yaml"), n, level="rotor_thrusts", set=settings, seed=seed,
                               threads=threads)
            obs, _ = vec.reset()
            rows = [obs]
            ended = 0
            for _ in range(steps):
                obs, _, term, trunc, info = vec.step(act(obs))
                ended += int(trunc.sum() + term.sum())
                rows.append(obs)
            got = np.array(rows)
            self.assertEqual(ended, n)
            for k in range(n):
                np.testing.assert_array_equal(got[:, k], serial[k], err_msg=f"copy {k}, {threads} threads")

    def test_position_setpoints_are_flown_by_the_vehicles_own_law(self):
        env = raven.Env(world("hover.yaml"), level="position", set={"duration": 8})
        obs, info = env.reset()
        self.assertEqual(env.action_space.names, ("x", "y", "z", "yaw"))
        done = False
        while not done:
            obs, _, terminated, truncated, info = env.step([0.5, -0.3, 1.4, 0.0])
            done = terminated or truncated
        self.assertFalse(terminated)
        self.assertLess(np.abs(info["true"][0, :3] - [0.5, -0.3, 1.4]).max(), 0.05)
        np.testing.assert_array_equal(obs[0, 12:15], [0.0, 0.0, 1.0])  # the scenario's own command, unchanged

    def test_a_python_law_is_a_row_of_compare(self):
        def hold(o):  # the collective that hovers, and nothing else
            return [0.5 * 9.81, 0.0, 0.0, 0.0]

        c = raven.compare(world("hover.yaml"), inner=["baseline", hold], set={"duration": 1})
        self.assertEqual(c.labels, ["baseline", "hold"])
        self.assertEqual(set(c.table[c.table["run"] == "hold"]["inner"]), {"hold"})
        self.assertTrue(c.summaries["hold"]["status"] == "ok")
        run = raven.fly(world("hover.yaml"), hold, set={"duration": 1})
        self.assertEqual(run.state_hash, c.summaries["hold"]["state_hash"])

    def test_a_python_law_is_a_sweeps_combination(self):
        class Creep:  # the command, raised by a little more at every call: a law with state of its own
            name, level = "creep", "position"

            def __init__(self):
                self.calls = 0

            def __call__(self, o):
                self.calls += 1
                return [o[12], o[13], o[14] + 1e-4 * min(self.calls, 300), o[15]]

        law = Creep()
        with tempfile.TemporaryDirectory(prefix="raven_py_sweep_user_") as tmp:
            s = raven.sweep(world("circle_pillar.yaml"), theta_fail=[-2.06, 0.5], inner=law, after_failure=0.5,
                            jobs=2, out=tmp)
            self.assertEqual(sorted(set(s.rows["combo"])),
                             ["ai-ao", "ai-bo", "bi-ao", "bi-bo", "creep-ao", "creep-bo"])
            self.assertEqual(set(s.rows["status"]), {"ok"})
            self.assertTrue(set(s.regions["combo"]) >= {"creep-bo", "creep-ao"})
            self.assertEqual(law.calls, 0)  # the missions flew copies, in the workers
            # Every mission starts from a fresh copy: a mission flown alone, on one
            # worker, is the same row as among the others.
            alone = raven.sweep(world("circle_pillar.yaml"), theta_fail=[0.5], combos=["creep-ao"], inner=Creep(),
                                after_failure=0.5, jobs=1)
            row = s.rows[(s.rows["combo"] == "creep-ao") & (s.rows["theta_fail_rad"] == 0.5)]
            self.assertEqual(list(row["state_hash"]), list(alone.rows["state_hash"]))
            # The law flies: its rows are not the baseline's, which it would be without it.
            bi = s.rows[s.rows["combo"] == "bi-ao"]["state_hash"].tolist()
            self.assertNotEqual(s.rows[s.rows["combo"] == "creep-ao"]["state_hash"].tolist(), bi)
            # Resumed without the law: a clear error, nothing flown.
            with self.assertRaises(ValueError) as cm:
                raven.sweep(world("circle_pillar.yaml"), theta_fail=[-2.06, 0.5], after_failure=0.5, out=tmp,
                            resume=True, combos=["bi-bo", "bi-ao", "ai-bo", "ai-ao", "creep-bo", "creep-ao"])
            self.assertIn("raven.sweep(..., inner=...)", str(cm.exception))
            again = raven.sweep(world("circle_pillar.yaml"), theta_fail=[-2.06, 0.5], inner=Creep(),
                                after_failure=0.5, out=tmp, resume=True)
            self.assertEqual((again.ran, again.reused), (0, len(s.rows)))
        with self.assertRaises(ValueError):
            raven.sweep(world("circle_pillar.yaml"), theta_fail=[0.5], inner=lambda o: o)  # no name to give it
        with self.assertRaises(TypeError):
            raven.sweep(world("circle_pillar.yaml"), theta_fail=[0.5], inner=3)

    def test_bad_input_is_a_clear_error(self):
        env = raven.Env(world("hover.yaml"), level="rotor_thrusts", set={"duration": 1})
        env.reset()
        for bad, err, words in (([1.0, 2.0, 3.0], ValueError, "expected 4 numbers"),
                                (np.zeros((2, 4)), ValueError, "expected"),
                                ([1.0, float("nan"), 1.0, 1.0], ValueError, "NaN"),
                                ([1.0, 1.0, float("inf"), 1.0], ValueError, "Inf"),
                                ("abcd", TypeError, "array of numbers"),
                                (None, TypeError, "array of numbers"),
                                ([[1, 2], [3]], (TypeError, ValueError), "")):
            with self.assertRaises(err, msg=repr(bad)) as cm:
                env.step(bad)
            self.assertIn(words, str(cm.exception))
        env.step([1.2, 1.2, 1.2, 1.2])  # still flying after the refusals
        for args, words in ((("q9", 1, 0.5), "no vehicle named"), ((3, 1, 0.5), "does not exist"),
                            ((0, 5, 0.5), "rotor 5 does not exist"), ((0, 0, 0.5), "rotor 0"),
                            ((0, 1, -0.1), "[0, 1]"), ((0, 1, float("nan")), "[0, 1]")):
            with self.assertRaises(ValueError) as cm:
                env.fail(*args)
            self.assertIn(words, str(cm.exception))
        with self.assertRaises(ValueError):
            raven.Env(world("hover.yaml"), level="thrust")
        with self.assertRaises(ValueError):
            raven.Env(world("hover.yaml"), vehicles=["q7"])

        def raises(o):
            raise ZeroDivisionError("my law's bug")

        for law, words in ((raises, "ZeroDivisionError: my law's bug"), (lambda o: None, "returned NoneType"),
                           (lambda o: "abcd", "returned str"), (lambda o: [1.0, 2.0], "returned 2 numbers"),
                           (lambda o: [float("nan")] * 4, "non-finite")):
            with self.assertRaises(raven.ControllerError) as cm:
                raven.fly(world("hover.yaml"), law, set={"duration": 0.1})
            self.assertIn(words, str(cm.exception))
            self.assertIn("vehicle q1 at t = 0 s", str(cm.exception))
        with self.assertRaises(raven.ControllerError):
            raven.compare(world("hover.yaml"), inner=["baseline", raises], set={"duration": 0.1})
        ended = raven.Env(world("hover.yaml"), level="builtin", set={"duration": 0.02})
        ended.reset()
        ended.step([])
        ended.step([])
        with self.assertRaises(RuntimeError) as cm:
            ended.step([])
        self.assertIn("call reset()", str(cm.exception))


class OwnController(unittest.TestCase):
    """The README's "Your own controller": a PD law of about 20 lines hovers and flies the circle mission."""

    def test_the_readme_law_hovers_and_flies_the_circle(self):
        readme = read_text(os.path.join(ROOT, "README.md"))
        section = readme[readme.index("\n## Your own controller\n"):]
        code = section[section.index("```python\n") + len("```python\n"):]
        code = code[:code.index("```")]
        self.assertLessEqual(len(code.strip().splitlines()), 30)
        example = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                                 timeout=900)
        self.assertEqual(example.returncode, 0, example.stderr)
        out = example.stdout
        print(out, file=sys.stderr)
        # The example prints per world its end: "WORLD: t = T s, worst error E m, ended: REASON".
        ends = dict(re.findall(r"^(\w+): t = ([\d.]+) s", out, re.M))
        errors = dict(re.findall(r"^(\w+): .*worst error ([\d.]+) m", out, re.M))
        self.assertEqual(set(ends), {"hover", "circle_pillar_flight"})
        self.assertAlmostEqual(float(ends["hover"]), 10.0, places=6)          # flown to its end, nothing fell
        self.assertAlmostEqual(float(ends["circle_pillar_flight"]), 30.0, places=6)
        self.assertLess(float(errors["hover"]), 0.05)
        self.assertLess(float(errors["circle_pillar_flight"]), 0.5)
        self.assertRegex(out, r"(?m)^baseline\s+1\.000\s")  # the comparison, normalised by the baseline
        self.assertRegex(out, r"(?m)^pd\s+\d+\.\d+\s")  # and the law's row
