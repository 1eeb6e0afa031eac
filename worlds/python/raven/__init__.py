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

import copy

import numpy as np

from raven._raven import ControllerError, ScenarioError
from raven import _raven

ScenarioError.__module__ = "raven"
ScenarioError.__doc__ = ("A bad scenario, override or value: the command line's one line, "
                         "'file:line:col: error: ...' (or '--set KEY: error: ...'). A ValueError.")

ControllerError.__module__ = "raven"
ControllerError.__doc__ = ("A controller of yours failed inside a run: it raised, or returned something other "
                           "than 4 finite numbers. A RuntimeError; the message names the vehicle and the time.")

__all__ = ["ScenarioError", "ControllerError", "Scenario", "Run", "Comparison", "Sweep", "Env", "VecEnv", "Box",
           "load", "loads", "run", "fly", "compare", "sweep", "to_dataframe", "build_hash", "OBSERVATION", "LEVELS"]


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
    or a comma string), or controllers of yours (callables ``obs -> action``,
    see :func:`fly`), each a row named by its ``name`` attribute (else its
    class's name) and flown at its ``level`` attribute (else
    ``collective_and_torques``), every vehicle with its own copy. ``outer``: for formation worlds, baseline and/or
    adaptive. ``set``, ``seed``: applied to every run (see :func:`load`).
    ``out``: also write compare.csv, compare.md and a folder per run there.
    Returns a :class:`Comparison`; ``.table`` is the tidy DataFrame, ``.wide()`` compare.md's layout.
    """
    if isinstance(inner, str):
        inner = inner.split(",")
    if isinstance(outer, str):
        outer = outer.split(",") if outer else []
    names, user = [], []
    for law in inner:
        if isinstance(law, str):
            names.append(law)
            continue
        name, level = _controller_name(law), _controller_level(law)
        if name in names:
            raise ValueError(f"raven: inner: two loops named {name!r} (give your controller a .name)")
        # One copy per vehicle: a controller's state is its vehicle's own.
        count = len(load(path, set=set).vehicles)
        user.append((name, level, [copy.deepcopy(law) for _ in range(count)]))
        names.append(name)

    def fly(folder):
        c = Comparison(_raven.compare(os.fspath(path), names, list(outer), _overrides(set), _seed(seed),
                                      folder, bool(progress), user))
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
          out=None, resume=False, progress=False, plot=False, severity=None, inner=None):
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

    ``inner``: controllers of yours (one, or a list; callables ``obs -> action``
    as for :func:`compare`, named by their ``name`` attribute, flown at their
    ``level``), each a combination's inner loop: ``NAME-bo`` and ``NAME-ao``
    beside the four of ``combos="all"`` when ``combos`` is not given, or
    wherever ``combos`` names them. Every vehicle of every mission flies its
    own ``copy.deepcopy`` of it, made in the worker process that flies the
    mission (missions fly in forked processes: what a controller records
    there does not reach this one; keep the results in the rows). A resumed
    sweep needs the same controllers again.
    """
    user = []
    if inner is not None:
        laws = list(inner) if isinstance(inner, (list, tuple)) else [inner]
        for law in laws:
            if not callable(law):
                raise TypeError(f"raven: inner: a controller must be callable (obs -> action), "
                                f"got {type(law).__name__}")
            name = _controller_name(law)
            if not name.replace("_", "").isalnum() or name in ("bi", "ai", "baseline", "mrac", "cmrac", "apc",
                                                                 "bgf", "capc", "tdr"):
                raise ValueError(f"raven: inner: {name!r} cannot name a combination's inner loop (letters, "
                                 f"digits and _, not a built-in law's name; give your controller a .name)")
            if any(name == u[0] for u in user):
                raise ValueError(f"raven: inner: two controllers named {name!r} (give each a .name)")
            user.append((name, _controller_level(law), law))
        if combos is None:
            combos = ["bi-bo", "bi-ao", "ai-bo", "ai-ao"] + [f"{u[0]}-{o}" for u in user for o in ("bo", "ao")]
    if isinstance(combos, (list, tuple)):
        combos = ",".join(combos)
    if severity is not None:
        if loss is not None:
            raise ValueError("raven: give loss= or its old name severity=, not both")
        loss = severity
    args = (_axis_text(theta_fail, "theta_fail"), _axis_text(loss, "loss"), combos or "", _set_axes(set),
            int(seeds), int(seed), float(after_failure), int(jobs))

    def fly(folder):
        result = _raven.sweep(os.fspath(path), *args, folder, bool(resume), bool(progress), bool(plot), user)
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


# --- Your own controller ------------------------------------------------------------------------

OBSERVATION = ("x", "y", "z", "vx", "vy", "vz", "roll", "pitch", "yaw", "p", "q", "r",
               "cmd_x", "cmd_y", "cmd_z", "cmd_yaw", "cmd_vx", "cmd_vy")
OBSERVATION_UNITS = ("m", "m", "m", "m/s", "m/s", "m/s", "rad", "rad", "rad", "rad/s", "rad/s", "rad/s",
                     "m", "m", "m", "rad", "m/s", "m/s")
LEVELS = {
    "rotor_thrusts": (("T1", "T2", "T3", "T4"), ("N", "N", "N", "N")),
    "collective_and_torques": (("U1", "U2", "U3", "U4"), ("N", "N", "N", "N m")),
    "attitude": (("U1", "roll", "pitch", "yaw_rate"), ("N", "rad", "rad", "rad/s")),
    "position": (("x", "y", "z", "yaw"), ("m", "m", "m", "rad")),
    "builtin": ((), ()),
}


class Box:
    """A space described by shape, bounds and names (Gymnasium's Box, duck-typed: Gymnasium is not needed).

    ``shape``, ``low``, ``high`` (numpy arrays of ``shape``), ``dtype``, ``names`` (of the last axis) and
    ``units``; ``contains(x)`` and ``sample(rng)``.
    """

    def __init__(self, low, high, shape, names, units):
        import numpy as np
        self.shape = tuple(shape)
        self.dtype = np.float64
        self.low = np.broadcast_to(np.asarray(low, dtype=float), self.shape).copy()
        self.high = np.broadcast_to(np.asarray(high, dtype=float), self.shape).copy()
        self.names = tuple(names)
        self.units = tuple(units)

    def contains(self, x):
        import numpy as np
        x = np.asarray(x, dtype=float)
        return x.shape == self.shape and bool(np.all(x >= self.low) and np.all(x <= self.high))

    def sample(self, rng=None):
        import numpy as np
        rng = rng if rng is not None else np.random.default_rng()
        lo = np.where(np.isfinite(self.low), self.low, -1.0)
        hi = np.where(np.isfinite(self.high), self.high, 1.0)
        return rng.uniform(lo, hi)

    def __repr__(self):
        return f"Box(shape={self.shape}, names={self.names})"


def _spec(world, set, seed):
    if isinstance(world, Scenario):
        if set is not None or seed is not None:
            world = loads(world.text, source=world.source, set=list(world.overrides) + _overrides(set),
                          seed=seed if seed is not None else world.seed)
        return world._spec
    return load(world, set=set, seed=seed)._spec


def _vehicle_indices(spec, vehicles):
    names = list(spec.vehicles)
    if vehicles is None:
        return []
    if isinstance(vehicles, (str, numbers.Integral)):
        vehicles = [vehicles]
    out = []
    for v in vehicles:
        out.append(_vehicle_index(names, v))
    return out


def _vehicle_index(names, v):
    if isinstance(v, str):
        if v not in names:
            raise ValueError(f"raven: no vehicle named {v!r} (the world has {', '.join(names)})")
        return names.index(v)
    if isinstance(v, bool) or not isinstance(v, numbers.Integral):
        raise TypeError(f"raven: a vehicle is a name or an index, got {v!r}")
    if not 0 <= int(v) < len(names):
        raise ValueError(f"raven: vehicle {int(v)} does not exist (the world has {len(names)}: "
                         f"indices 0-{len(names) - 1})")
    return int(v)


def _ends(terminate_on):
    known = {"crash", "down", "collision"}
    terminate_on = set_() if terminate_on is None else set_(terminate_on)
    bad = terminate_on - known
    if bad:
        raise ValueError(f"raven: terminate_on: unknown {sorted(bad)} (known: crash, down, collision)")
    return "crash" in terminate_on, "down" in terminate_on, "collision" in terminate_on


set_ = set  # the builtin, where a parameter named `set` hides it


class Env:
    """A scenario flown step by step by your controller, with Gymnasium's semantics.

    ``Env(world, level="collective_and_torques", vehicles=None, set=None, seed=None, reward=None,
    terminate_on=("crash", "down"))``: ``world`` a scenario file (or a :class:`Scenario`); ``level`` what
    an action is (``rotor_thrusts``: T1-T4 [N], the mixer bypassed, saturation and motor lag applied;
    ``collective_and_torques``: U1 [N], U2 [N], U3 [N], U4 [N m] through Raven's allocator, where its own
    laws command; ``attitude``: U1 [N] with roll, pitch [rad] and yaw rate [rad/s] setpoints flown by the
    hover PD's attitude loop at the controller rate; ``position``: a setpoint x, y, z [m], yaw [rad] flown by the vehicle's own inner loop;
    ``builtin``: Raven's laws fly, you observe); ``vehicles`` the flown vehicles (names or indices; None:
    all).

    One step is one controller period. ``reset(seed=None, options=None) -> (obs, info)``; ``step(action)
    -> (obs, reward, terminated, truncated, info)``. ``obs`` has a row per flown vehicle of
    :data:`OBSERVATION` (the motion-capture measurement the controller reads, with the world's rate,
    noise and delay, then the command); ``action`` a row of 4 per flown vehicle (any array of that many
    numbers). ``info``: ``t`` [s], ``true`` (the true states, rows as obs's first 12 columns),
    ``termination`` (why it ended, "" while flying). ``reward(obs, action, info) -> float`` (default 0).
    ``terminated`` on a flown vehicle's crash or coming down (``terminate_on``), a collision event if
    asked, or a numerical fault; ``truncated`` at the scenario's duration. ``fail(vehicle, rotor,
    remaining)`` injects a rotor failure now.
    """

    def __init__(self, world, level="collective_and_torques", vehicles=None, set=None, seed=None, reward=None,
                 terminate_on=("crash", "down")):
        if level not in LEVELS:
            raise ValueError(f"raven: level: unknown action level {level!r} (known: {', '.join(LEVELS)})")
        spec = _spec(world, set, seed)
        self._names = list(spec.vehicles)
        self._env = _raven.Env(spec, level, _vehicle_indices(spec, vehicles), *_ends(terminate_on))
        self.level = level
        self.name = spec.name
        self.reward = reward
        self.dt = 1.0 / spec.controller_hz
        n = len(self._env.flown)
        self.vehicles = [self._names[i] for i in self._env.flown]
        self.observation_space = Box(-math.inf, math.inf, (n, len(OBSERVATION)), OBSERVATION, OBSERVATION_UNITS)
        names, units = LEVELS[level]
        high = math.inf
        low = -math.inf
        if level == "rotor_thrusts":
            import numpy as np
            low = 0.0
            high = np.repeat(np.asarray(spec.max_thrust_N)[self._env.flown][:, None], 4, axis=1)
        self.action_space = Box(low, high, (n, len(names)), names, units)
        self._obs = self._env.observation()

    def reset(self, seed=None, options=None):
        """A fresh flight (the scenario's seed, or ``seed``): ``(obs, info)``."""
        self._obs = self._env.reset(_seed(seed))
        return self._obs, self._info()

    def step(self, action):
        """One controller period with ``action``: ``(obs, reward, terminated, truncated, info)``."""
        import numpy as np
        a = np.asarray(action, dtype=float) if not isinstance(action, (str, bytes)) and action is not None else action
        if self.level != "builtin" and getattr(a, "size", None) == self.action_space.shape[0] * 4 \
                and a.shape not in (self.action_space.shape, (a.size,)):
            raise ValueError(f"action: expected shape {self.action_space.shape} or ({a.size},), got {a.shape}")
        obs, terminated, truncated = self._env.step(a if a is not None else action)
        info = self._info()
        reward = float(self.reward(obs, a, info)) if self.reward is not None else 0.0
        self._obs = obs
        return obs, reward, bool(terminated), bool(truncated), info

    def _info(self):
        return {"t": self._env.time_s, "true": self._env.true_states(), "termination": self._env.termination}

    def fail(self, vehicle, rotor, remaining, over_s=0.0):
        """A rotor failure now, as a scenario's ``failures:`` entry at this time gives it.

        ``vehicle``: name or index; ``rotor``: 1-4 as in scenario files, or ``"all"``; ``remaining``: the
        effectiveness lambda left, in [0, 1] (1 - remaining is the loss; 0: the rotor lost); ``over_s``: reached along a ramp
        over this many seconds (a scenario failure's ``ramp``; 0: at once).
        """
        i = _vehicle_index(self._names, vehicle)
        if rotor == "all":
            k = -1
        elif isinstance(rotor, bool) or not isinstance(rotor, numbers.Integral) or not 1 <= int(rotor) <= 4:
            raise ValueError(f"raven: rotor {rotor!r} does not exist (1-4, or 'all')")
        else:
            k = int(rotor) - 1
        if isinstance(remaining, bool) or not isinstance(remaining, numbers.Real) or \
                not (0.0 <= float(remaining) <= 1.0):
            raise ValueError(f"raven: remaining {remaining!r}: the effectiveness left must be in [0, 1]")
        if isinstance(over_s, bool) or not isinstance(over_s, numbers.Real) or not 0.0 <= float(over_s) <= 1e6:
            raise ValueError(f"raven: over_s {over_s!r}: the ramp's length must be in [0, 1e6] s")
        self._env.fail(i, k, float(remaining), float(over_s))

    time = property(lambda self: self._env.time_s, doc="Simulated time [s].")
    state_hash = property(lambda self: self._env.state_hash, doc="The state hash (as a run's summary gives it).")
    events = property(lambda self: list(self._env.events), doc="(t, vehicle, kind, detail) of the run so far.")

    def design(self, vehicle=0):
        """The designed inner loop of a vehicle (K_x, the predictor's matrices, trim figures): a dict."""
        return self._env.design(_vehicle_index(self._names, vehicle))

    def loop_state(self, vehicle=0):
        """The built-in inner loop's state now (its start, right after reset): a dict."""
        return self._env.loop_state(_vehicle_index(self._names, vehicle))

    def true_state(self, vehicle=0):
        """The true state of a vehicle: p, v, rpy, w_B, q_wxyz, rotor thrusts and effectiveness."""
        return self._env.true_state(_vehicle_index(self._names, vehicle))

    def __repr__(self):
        return f"<raven.Env {self.vehicles} at {self.level}, t = {self.time:g} s>"


class VecEnv:
    """``n`` copies of a world stepped together in C++ on ``threads`` threads (0: all cores).

    Copy k is seeded ``seed + k``; a copy that terminates or is truncated is reset at once (seed ``seed + k
    + n e`` at its e-th reset), as Gymnasium's vector environments do: its row of ``obs`` is then the new
    episode's first, the last is in ``info["final_observation"][k]``. ``reset(seed=None) -> (obs, info)``;
    ``step(actions) -> (obs, rewards, terminated, truncated, info)`` with ``actions`` of shape (n,
    vehicles, 4) (or anything of n x vehicles x 4 numbers), ``obs`` (n, vehicles, 18). Copy k's trajectory
    is a serial :class:`Env`'s with seed ``seed + k``, whatever the number of threads.
    """

    def __init__(self, world, n, level="collective_and_torques", vehicles=None, set=None, seed=0, threads=0,
                 terminate_on=("crash", "down")):
        if level not in LEVELS:
            raise ValueError(f"raven: level: unknown action level {level!r} (known: {', '.join(LEVELS)})")
        if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 1:
            raise ValueError(f"raven: n: a VecEnv needs at least 1 copy, got {n!r}")
        spec = _spec(world, set, None)
        self.seed = _seed(seed)
        self._env = _raven.VecEnv(spec, int(n), level, _vehicle_indices(spec, vehicles), self.seed, int(threads),
                                  *_ends(terminate_on))
        self.num_envs = int(n)
        self.level = level
        self.threads = self._env.threads

    def reset(self, seed=None, options=None):
        if seed is not None:
            self.seed = _seed(seed)
        return self._env.reset(self.seed), {}

    def step(self, actions):
        import numpy as np
        obs, term, trunc = self._env.step(actions)
        info = {}
        ended = np.flatnonzero(term | trunc)
        if ended.size:
            info["final_observation"] = {int(k): self._env.final_observation(int(k)) for k in ended}
            info["termination"] = {int(k): self._env.final_termination(int(k)) for k in ended}
        return obs, np.zeros(self.num_envs), term, trunc, info

    def state_hash(self, k):
        return self._env.state_hash(int(k))

    def __repr__(self):
        return f"<raven.VecEnv {self.num_envs} copies at {self.level} on {self.threads} threads>"


def _controller_name(c):
    return str(getattr(c, "name", None) or getattr(c, "__name__", None) or type(c).__name__)


def _controller_level(c):
    level = getattr(c, "level", "collective_and_torques")
    if level not in LEVELS or level == "builtin":
        raise ValueError(f"raven: controller {_controller_name(c)}: unknown level {level!r} "
                         f"(known: rotor_thrusts, collective_and_torques, attitude, position)")
    return level


def fly(world, controller, level=None, vehicles=None, set=None, seed=None, out=None):
    """Flies a scenario with your controller as ``raven run`` flies it, and returns a :class:`Run`.

    ``controller``: a callable ``obs -> action``, called at every controller update of each flown vehicle
    with that vehicle's row of :data:`OBSERVATION` (a numpy array of 18), returning 4 numbers at ``level``
    (default: the controller's ``level`` attribute, else ``collective_and_torques``). Each flown vehicle
    gets its own copy of it (``copy.deepcopy``); the others fly their own laws. The summary, time series
    and state hash are a run's, with the failures, noise and delay of the world. A controller that raises
    or returns anything but 4 finite numbers ends the run with :class:`ControllerError`.
    """
    if not callable(controller):
        raise TypeError(f"raven: controller must be callable (obs -> action), got {type(controller).__name__}")
    level = level or _controller_level(controller)
    if level not in LEVELS or level == "builtin":
        raise ValueError(f"raven: level: unknown action level {level!r} "
                         f"(known: rotor_thrusts, collective_and_torques, attitude, position)")
    spec = _spec(world, set, seed)
    flown = _vehicle_indices(spec, vehicles) or list(range(len(spec.vehicles)))
    copies = [(i, level, copy.deepcopy(controller)) for i in flown]
    columns, array, summary = _raven.run_with(spec, copies, os.fspath(out) if out is not None else "")
    return Run(columns, array, json.loads(summary))
