"""Raven from Python: load a scenario, fly it, read its figures.

The same libraries as the ``raven`` command (not the command itself): a
scenario loaded here is the one ``raven run`` would fly, and with the same
seed a run gives the same time series, summary and state hash.

    import raven
    run = raven.run("worlds/default.yaml", set={"duration": 5}, seed=3)
    run.dataframe()          # the time series (timeseries.csv's columns)
    run.summary["swarm"]     # summary.json, as a dict
    raven.compare("worlds/default.yaml", inner=["baseline", "mrac"],
                  outer=["baseline", "adaptive"]).wide()

Overrides (``set=``) are ``raven run --set``'s: a dict ``{"vehicles.0.mass":
0.6}`` (values written as YAML: True -> true, lists -> [a, b]) or a list of
``"key=value"`` strings. Bad input raises :class:`ScenarioError` (a
ValueError) whose message is the command line's one line, e.g.
``worlds/default.yaml:1:1: error: ...``.

numpy is needed; pandas only for the DataFrames (imported when first used).
"""

import io
import json
import math
import numbers
import os
import tempfile

import numpy as np

from raven._raven import ScenarioError
from raven import _raven

ScenarioError.__module__ = "raven"
ScenarioError.__doc__ = ("A bad scenario, override or value: the command line's one line, "
                         "'file:line:col: error: ...' (or '--set KEY: error: ...'). A ValueError.")

__all__ = ["ScenarioError", "Scenario", "Run", "Comparison", "Sweep", "load", "loads", "run", "compare", "sweep",
           "to_dataframe", "build_hash"]


def build_hash():
    """The build's git hash, as every summary records it."""
    return _raven.build_hash()


def _pandas():
    try:
        import pandas
    except ImportError as e:  # pragma: no cover - pandas is installed with the module's dependencies
        raise ImportError("raven: DataFrames need pandas (Debian: apt-get install python3-pandas)") from e
    return pandas


def _yaml(value):
    """A Python value as the YAML text of an override's value."""
    if isinstance(value, str):
        return value
    if value is None:
        return "null"
    if isinstance(value, bool) or type(value).__name__ == "bool_":
        return "true" if value else "false"
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        x = float(value)
        if math.isnan(x):
            return ".nan"
        if math.isinf(x):
            return ".inf" if x > 0 else "-.inf"
        return repr(x)
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {_yaml(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple)) or hasattr(value, "tolist"):
        items = value.tolist() if hasattr(value, "tolist") else value
        return "[" + ", ".join(_yaml(v) for v in items) + "]"
    raise TypeError(f"raven: cannot write {type(value).__name__} {value!r} as a scenario value")


def _overrides(set):
    """set= as the list of "key=value" strings the libraries take."""
    if set is None:
        return []
    if isinstance(set, str):
        return [set]
    if isinstance(set, dict):
        return [f"{k}={_yaml(v)}" for k, v in set.items()]
    out = list(set)
    for kv in out:
        if not isinstance(kv, str):
            raise TypeError(f"raven: set= takes a dict or 'key=value' strings, got {kv!r}")
    return out


def _seed(seed):
    if seed is None:
        return None
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral):
        raise TypeError(f"raven: seed must be a whole number >= 0, got {seed!r}")
    return int(seed)


class Run:
    """One flown scenario: its time series and its summary.

    ``columns`` are timeseries.csv's (``t``, then per vehicle ``NAME.x``,
    ...); ``array`` holds one row per log period (rows x columns);
    ``summary`` is summary.json as a dict (``status`` is ``"ok"``, or
    ``"numerical_fault"`` with ``fault`` when the watchdog stopped the run).
    """

    def __init__(self, columns, array, summary):
        self.columns = list(columns)
        self.array = array
        self.summary = summary

    @property
    def timeseries(self):
        """The time series as a dict: column name -> 1-D numpy array (views of ``array``)."""
        return {c: self.array[:, i] for i, c in enumerate(self.columns)}

    def dataframe(self):
        """The time series as a pandas DataFrame, one column per timeseries.csv column."""
        return _pandas().DataFrame(self.array, columns=self.columns, copy=True)

    @property
    def state_hash(self):
        """The final state hash (what reproducing the run must give)."""
        return self.summary["state_hash"]

    @property
    def ok(self):
        """False if the state watchdog stopped the run (see ``summary["fault"]``)."""
        return self.summary["status"] == "ok"

    def plot(self, path=None):
        """The run's figures with matplotlib: trajectories from above (with the room and obstacles its summary
        records), d_min(t) for a formation, the failed vehicle's distance from its command and height.
        Returns the Figure; ``path``: also save it there (the extension gives the format)."""
        from raven import plots
        return plots.plot_run(self, path)

    def __repr__(self):
        return (f"<raven.Run {self.summary['scenario']} seed {self.summary['seed']}: {self.summary['status']}, "
                f"{self.array.shape[0]} rows x {self.array.shape[1]} columns>")


def to_dataframe(run):
    """The time series of a :class:`Run` as a pandas DataFrame (``run.dataframe()``)."""
    return run.dataframe()


class Scenario:
    """A scenario parsed and checked as ``raven validate`` checks it (overrides and seed applied)."""

    def __init__(self, spec):
        self._spec = spec

    name = property(lambda self: self._spec.name, doc="The scenario's name (the file stem unless it says one).")
    source = property(lambda self: self._spec.source, doc="The file it came from.")
    text = property(lambda self: self._spec.text, doc="Its YAML as read (before overrides).")
    content_hash = property(lambda self: self._spec.content_hash, doc="FNV-1a 64 of its text.")
    overrides = property(lambda self: list(self._spec.overrides), doc="The key=value overrides applied, in order.")
    warnings = property(lambda self: list(self._spec.warnings),
                        doc="What will not fly as it reads: 'file:line:col: warning: field: ...' lines, as raven validate prints.")
    seed = property(lambda self: self._spec.seed, doc="The run seed.")
    duration_s = property(lambda self: self._spec.duration_s, doc="Simulated time [s].")
    dt_s = property(lambda self: self._spec.dt_s, doc="Physics step [s].")
    log_hz = property(lambda self: self._spec.log_hz, doc="Rows of the time series per second.")
    vehicles = property(lambda self: list(self._spec.vehicles), doc="The vehicles' names.")
    formation = property(lambda self: self._spec.formation, doc="True for a formation mission (ch. 6).")

    def run(self, out=None, progress=False):
        """Flies the scenario; returns a :class:`Run`.

        ``out``: also write timeseries.csv and summary.json into this folder,
        as ``raven run --out`` does. ``progress``: the progress line on stderr.
        Ctrl-C stops the run with KeyboardInterrupt.
        """
        columns, array, summary = _raven.run(self._spec, os.fspath(out) if out is not None else "", bool(progress))
        return Run(columns, array, json.loads(summary))

    def __repr__(self):
        return (f"<raven.Scenario {self.name} from {self.source}: {len(self.vehicles)} vehicles, "
                f"{self.duration_s:g} s, seed {self.seed}>")


def load(path, set=None, seed=None):
    """Loads a scenario file (YAML) as ``raven run PATH --set ... --seed N`` would.

    ``set``: overrides, a dict ``{"duration": 2, "vehicles.0.controller.type":
    "mrac"}`` or a list of ``"key=value"`` strings. ``seed``: the run seed
    (None keeps the scenario's). Raises :class:`ScenarioError` with the
    located message (``file:line:col: error: ...``) for a bad file, key or value.
    """
    return Scenario(_raven.load(os.fspath(path), _overrides(set), _seed(seed)))


def loads(text, source="<string>", set=None, seed=None):
    """Parses a scenario from YAML text; ``source`` names it in errors. Otherwise as :func:`load`."""
    return Scenario(_raven.parse(text, source, _overrides(set), _seed(seed)))


def run(path, set=None, seed=None, out=None, progress=False):
    """Loads and flies a scenario file: ``load(path, set, seed).run(out, progress)``. Returns a :class:`Run`."""
    return load(path, set=set, seed=seed).run(out=out, progress=progress)


class Comparison:
    """A scenario flown once per inner (and outer) loop, as ``raven compare`` flies it.

    ``table`` is compare.csv as a DataFrame, tidy and of one shape for every
    world: a row per run and figure, columns ``run`` (e.g.
    ``"mrac/adaptive"``), ``inner``, ``outer``, ``vehicle``, ``figure``
    (compare.md's names: ``"tracking error (norm.)"``, ``"d_min"``, ...),
    ``value`` (float, NaN when absent), ``unit``, ``status`` (``ok``;
    ``fault``: the watchdog stopped the run, its figures are not results;
    ``absent``: the note says why) and ``note``. ``wide()`` pivots it to
    compare.md's layout, a row per run and a column per figure.
    ``markdown`` is the table ``raven compare`` prints, ``csv`` compare.csv's
    text, ``summaries`` each run's summary.json by label.
    """

    def __init__(self, result):
        self.scenario = result["scenario"]
        self.labels = list(result["labels"])
        self.csv = result["csv"]
        self.markdown = result["markdown"]
        self.summaries = {label: json.loads(s) for label, s in zip(self.labels, result["summaries"])}
        self.runs = {}  # label -> Run, with its time series (filled by compare())
        self._table = None

    @property
    def table(self):
        """compare.csv as a pandas DataFrame (see the class)."""
        if self._table is None:
            self._table = read_compare_csv(io.StringIO(self.csv))
        return self._table

    def wide(self):
        """The table with a row per run (in flying order) and a column per figure (in compare.csv's order)."""
        t = self.table
        figures = list(dict.fromkeys(t["figure"]))
        return t.pivot(index="run", columns="figure", values="value").loc[self.labels, figures]

    def plot(self, path=None):
        """The runs side by side with matplotlib, as ``raven plot`` of a compare folder draws them: each run's
        trajectories from above, d_min(t) overlaid, the headline figures as bars. Returns the Figure;
        ``path``: also save it there."""
        from raven import plots
        return plots.plot_comparison(self, path)

    def __repr__(self):
        return f"<raven.Comparison {self.scenario}: {', '.join(self.labels)}>"


def read_compare_csv(path_or_buffer):
    """Reads a compare.csv (``raven compare``'s, or ``Comparison.csv``) into the tidy DataFrame of ``Comparison.table``."""
    text = {c: str for c in ("run", "inner", "outer", "vehicle", "figure", "unit", "status", "note")}
    return _pandas().read_csv(path_or_buffer, dtype=text, keep_default_na=False, na_values={"value": [""]})


def compare(path, inner=("baseline", "mrac", "cmrac"), outer=(), set=None, seed=None, out=None, progress=False):
    """Flies a scenario once per inner loop, crossed with the outer loops, as ``raven compare``.

    ``inner``: laws among baseline, mrac, cmrac, apc, bgf, capc, tdr (a list
    or a comma string). ``outer``: for formation worlds, baseline and/or
    adaptive. ``set``, ``seed``: applied to every run (see :func:`load`).
    ``out``: also write compare.csv, compare.md and a folder per run there.
    Returns a :class:`Comparison`; ``.table`` is the tidy DataFrame, ``.wide()`` compare.md's layout.
    """
    if isinstance(inner, str):
        inner = inner.split(",")
    if isinstance(outer, str):
        outer = outer.split(",") if outer else []
    def fly(folder):
        c = Comparison(_raven.compare(os.fspath(path), list(inner), list(outer), _overrides(set), _seed(seed),
                                      folder, bool(progress)))
        # Each run's time series, for Comparison.runs and plot().
        for label in c.labels:
            run_dir = os.path.join(folder, label.replace("/", "-"))
            csv = os.path.join(run_dir, "timeseries.csv")
            if os.path.exists(csv):
                with open(csv, encoding="utf-8") as f:
                    columns = f.readline().strip().split(",")
                array = np.loadtxt(csv, delimiter=",", skiprows=1, ndmin=2)
                c.runs[label] = Run(columns, array, c.summaries[label])
        return c

    if out is not None:
        return fly(os.fspath(out))
    with tempfile.TemporaryDirectory(prefix="raven_compare_") as folder:
        return fly(folder)


class Sweep:
    """A sweep flown as ``raven sweep`` flies it.

    ``rows``: runs.csv as a DataFrame (one row per mission, sorted by
    index); ``regions``: regions.csv (per loss, combination and --set
    value, the share of theta_fail with each class of collision, figs. 6-5
    and 6-6); ``regions_markdown``: the table ``raven sweep`` prints.
    ``total``, ``ran``, ``reused``, ``failed`` count missions, ``failures``
    lists the failed ones ("index: reason"); ``out`` is the folder, or None
    when the sweep ran in a temporary one.
    """

    def __init__(self, result, runs_csv, regions_csv, out):
        self.total = result["total"]
        self.ran = result["ran"]
        self.reused = result["reused"]
        self.failed = result["failed"]
        self.failures = list(result["failures"])
        self.wall_s = result["wall_s"]
        self.simulated_s = result["simulated_s"]
        self.regions_markdown = result["regions_markdown"]
        self.columns = list(result["columns"])
        self.plots = list(result["plots"])
        self.runs_csv = runs_csv
        self.regions_csv = regions_csv
        self.out = out
        self._rows = self._regions = None

    @property
    def rows(self):
        """runs.csv as a pandas DataFrame."""
        if self._rows is None:
            text_cols = {c: str for c in ("combo", "status", "reason", "state_hash") if c in self.columns}
            self._rows = _pandas().read_csv(io.StringIO(self.runs_csv), dtype=text_cols)
        return self._rows

    @property
    def regions(self):
        """regions.csv as a pandas DataFrame."""
        if self._regions is None:
            self._regions = _pandas().read_csv(io.StringIO(self.regions_csv))
        return self._regions

    def plot(self, path=None):
        """d_min, the departure radius and each mission's collision class against theta_fail with
        matplotlib, as ``raven plot`` of a sweep folder draws them (sweep_curves.png). Returns the Figure;
        ``path``: also save it there."""
        from raven import plots
        return plots.plot_sweep(self, path)

    def __repr__(self):
        return f"<raven.Sweep {self.total} missions ({self.ran} flown now, {self.failed} failed)>"


def _axis_text(values, what):
    """A sweep axis as the command line's text: a string as given, numbers as a comma list."""
    if values is None:
        return ""
    if isinstance(values, str):
        return values
    items = values.tolist() if hasattr(values, "tolist") else list(values)
    for v in items:
        if isinstance(v, bool) or not isinstance(v, numbers.Real):
            raise TypeError(f"raven: {what} takes numbers or a string, got {v!r}")
    return ",".join(repr(float(v)) for v in items)


def _set_axes(set):
    if set is None:
        return []
    if isinstance(set, str):
        return [set]
    if isinstance(set, dict):
        out = []
        for k, values in set.items():
            if isinstance(values, (list, tuple)) or hasattr(values, "tolist"):
                items = values.tolist() if hasattr(values, "tolist") else values
            else:
                items = [values]
            out.append(f"{k}=" + ",".join(_yaml(v) for v in items))
        return out
    return list(set)


def sweep(path, theta_fail=None, loss=None, combos=None, set=None, seeds=1, seed=1, after_failure=10.0, jobs=0,
          out=None, resume=False, progress=False, plot=False, severity=None):
    """Flies a scenario over a grid, as ``raven sweep`` does; returns a :class:`Sweep`.

    ``theta_fail``: failure phases [rad], numbers or the command line's
    ``"START:STOP:COUNT"``; ``loss``: the thrust the failed rotor(s) lose,
    fractions (0.75: a 75% loss, lambda = 0.25 left; ``severity`` is its old
    name, as the command line's ``--severity``);
    ``combos``: inner-outer pairs (``"all"`` or e.g. ``["bi-bo", "ai-ao"]``);
    ``set``: scenario keys crossed with the grid, ``{"key": [v1, v2]}`` or
    ``["key=v1,v2"]``; ``seeds``: replicates per point; ``seed``: the
    sweep's; ``after_failure``: seconds flown after the failure; ``jobs``:
    threads (0: all cores). ``out``: the sweep's folder (None: a temporary
    one, removed afterwards); ``resume``: finish the sweep in ``out``.
    ``plot``: regions.png with gnuplot. Every row is the same as the command
    line's for the same grid and seed. Ctrl-C does not stop a sweep.
    """
    if isinstance(combos, (list, tuple)):
        combos = ",".join(combos)
    if severity is not None:
        if loss is not None:
            raise ValueError("raven: give loss= or its old name severity=, not both")
        loss = severity
    args = (_axis_text(theta_fail, "theta_fail"), _axis_text(loss, "loss"), combos or "", _set_axes(set),
            int(seeds), int(seed), float(after_failure), int(jobs))

    def fly(folder):
        result = _raven.sweep(os.fspath(path), *args, folder, bool(resume), bool(progress), bool(plot))
        with open(os.path.join(folder, "runs.csv"), encoding="utf-8") as f:
            runs_csv = f.read()
        with open(os.path.join(folder, "regions.csv"), encoding="utf-8") as f:
            regions_csv = f.read()
        return result, runs_csv, regions_csv

    if out is not None:
        return Sweep(*fly(os.fspath(out)), out=os.fspath(out))
    if resume:
        raise ValueError("resume: give the folder of the sweep to finish (out=)")
    with tempfile.TemporaryDirectory(prefix="raven_sweep_") as folder:
        return Sweep(*fly(folder), out=None)
