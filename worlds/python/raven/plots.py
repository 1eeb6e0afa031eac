"""The figures of ``raven plot`` drawn with matplotlib: a run, a comparison, a sweep.

``Run.plot()``, ``Comparison.plot()`` and ``Sweep.plot()`` call these. Each
returns a ``matplotlib.figure.Figure`` (no pyplot, so no display is needed)
and, given ``path``, also saves it there (PNG, SVG, PDF: by the name's
extension). matplotlib is imported when a figure is first asked for (Debian:
python3-matplotlib, installed by .ci/install-deps).
"""

import math

import numpy as np

# The same colours as the command's figures: a run (or an inner/outer pair) by its place.
RUN_COLOURS = ["#555555", "#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#17becf"]
PAIR_COLOURS = {"bi-bo": "#555555", "bi-ao": "#d62728", "ai-bo": "#1f77b4", "ai-ao": "#2ca02c"}
CLASS_STYLES = [  # class, colour, marker, size: the rings' (render/plot_sweep.cpp)
    ("none", "#bbbbbb", "o", 12), ("pillar", "#000000", "o", 40), ("leading", "#1f77b4", "o", 40),
    ("trailing", "#d62728", "o", 40), ("opposite", "#2ca02c", "o", 40), ("other", "#9467bd", "o", 40),
    ("wall", "#8c564b", "s", 40), ("failed vehicle down", "#7f7f7f", "$\\circ$", 60),
    ("not flown to its end", "#ff7f0e", "x", 40)]
CLASS_COLUMNS = [("pillar", "c_pillar"), ("trailing", "c_trailing"), ("leading", "c_leading"),
                 ("opposite", "c_opposite"), ("other", "c_other"), ("wall", "c_wall")]


def _figure(width, height):
    try:
        from matplotlib.figure import Figure
    except ImportError as e:  # pragma: no cover - the message is the point
        raise ImportError("raven: plots need matplotlib (Debian: apt-get install python3-matplotlib, "
                          "or bash .ci/install-deps)") from e
    return Figure(figsize=(width, height), layout="constrained")


def _save(fig, path):
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig


def _vehicles(columns):
    return [c[:-2] for c in columns if c.endswith(".x") and "." not in c[:-2]]


def _series(run):
    return {c: run.array[:, i] for i, c in enumerate(run.columns)}


def _events(summary, kind):
    return [e for e in summary.get("events", []) if e.get("kind") == kind]


def _failed(summary, vehicles):
    """The failed vehicle's name (the first failure's), else the first vehicle."""
    for e in _events(summary, "failure"):
        if e.get("vehicle") in vehicles:
            return e["vehicle"], e["t_s"]
    return (vehicles[0] if vehicles else None), None


def _scenario_shapes(summary):
    """(room size, obstacles) of the scenario a summary records, or (None, [])."""
    from raven import loads  # the package, not this module
    try:
        spec = loads(summary["scenario_text"], source=summary.get("source") or "<summary>",
                     set=summary.get("overrides") or None)
    except Exception:  # a summary without a scenario that still parses: no shapes
        return None, []
    return spec._spec.room_size, spec._spec.obstacles


def _room_and_obstacles(ax, room, obstacles, half):
    """The room's walls and the obstacles; the view is the square of side 2 half about the origin (in the room)."""
    from matplotlib.patches import Circle, Rectangle
    hx = hy = half
    if room:
        ax.add_patch(Rectangle((-room[0] / 2, -room[1] / 2), room[0], room[1], fill=False, lw=2, ec="#444444"))
        hx, hy = min(half, room[0] / 2 + 0.25), min(half, room[1] / 2 + 0.25)
    ax.set_xlim(-hx, hx)
    ax.set_ylim(-hy, hy)
    for o in obstacles:
        ax.add_patch(Circle(tuple(o["centre"]), o["radius"], fc="#dcbd80", ec="#8a6d3b", zorder=3))
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(color="#e0e0e0")


def _half(runs, obstacles):
    """Half the side of the square that holds every path and obstacle with 0.5 m to spare (as raven plot's)."""
    half = 0.5
    for run in runs:
        ts = _series(run)
        for v in _vehicles(run.columns):
            for a in (".x", ".y"):
                x = ts[v + a][np.isfinite(ts[v + a])]
                if x.size:
                    half = max(half, float(np.abs(x).max()) + 0.5)
    for o in obstacles:
        half = max(half, max(abs(o["centre"][0]), abs(o["centre"][1])) + o["radius"] + 0.5)
    return math.ceil(half * 2) / 2


def _trajectories(ax, run, room, obstacles, title, half=None):
    ts = _series(run)
    veh = _vehicles(run.columns)
    failed, t_fail = _failed(run.summary, veh)
    _room_and_obstacles(ax, room, obstacles, half if half is not None else _half([run], obstacles))
    for i, v in enumerate(veh):
        ax.plot(ts[v + ".x"], ts[v + ".y"], lw=1.0, color=RUN_COLOURS[(i + 1) % len(RUN_COLOURS)], label=v)
    if failed is not None and t_fail is not None:
        k = int(np.searchsorted(ts["t"], t_fail - 1e-9))
        ax.plot(ts[failed + ".x"][k:], ts[failed + ".y"][k:], lw=3.0, color="#000000",
                label=f"{failed} after its failure")
        ax.plot(ts[failed + ".x"][k], ts[failed + ".y"][k], marker="*", ms=16, color="#cc0000", ls="",
                label="failure", zorder=5)
    hits = [e for e in _events(run.summary, "collision") if e.get("vehicle") in veh]
    if hits:
        k = [min(int(np.searchsorted(ts["t"], e["t_s"] - 1e-9)), len(ts["t"]) - 1) for e in hits]
        ax.plot([ts[e["vehicle"] + ".x"][j] for e, j in zip(hits, k)], [ts[e["vehicle"] + ".y"][j] for e, j in zip(hits, k)],
                marker="X", ms=12, color="#000000", ls="", label="collision", zorder=6)
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=7, loc="lower right")


def _swarm_line(summary):
    sw = summary.get("swarm") or {}
    parts = []
    if sw.get("d_min_m") is not None:
        parts.append(f"d_min {sw['d_min_m']:.2f} m")
    if sw.get("departure_radius_m") is not None:
        parts.append(f"departure {sw['departure_radius_m']:.2f} m")
    if sw:
        n = (sw.get("vehicle_collisions") or 0) + (sw.get("obstacle_collisions") or 0)
        parts.append("no collision" if n == 0 else f"{n} collision" + ("s" if n > 1 else ""))
    return ", ".join(parts)


def _label(summary):
    inner, outer = summary.get("inner_loop"), summary.get("outer_loop")
    return f"{inner}/{outer}" if outer else str(inner)


def plot_run(run, path=None):
    """A run: its trajectories from above (room and obstacles from its summary), d_min(t) when it has a
    formation, and the failed (else the first) vehicle's distance from its command and height."""
    s = run.summary
    ts = _series(run)
    veh = _vehicles(run.columns)
    failed, t_fail = _failed(s, veh)
    room, obstacles = _scenario_shapes(s)
    formation = "d_min" in ts
    fig = _figure(14, 8)
    grid = fig.add_gridspec(3 if formation else 2, 2, width_ratios=[1, 1.5])
    head = f"{s.get('scenario')}: inner {s.get('inner_loop')}"
    head += f", outer {s['outer_loop']}" if s.get("outer_loop") else ""
    fig.suptitle(f"{head}, seed {s.get('seed')}" + (f" — {_swarm_line(s)}" if formation else ""))
    _trajectories(fig.add_subplot(grid[:, 0]), run, room, obstacles, "trajectories from above")
    axes = []
    row = 0
    if formation:
        ax = fig.add_subplot(grid[row, 1])
        ax.plot(ts["t"], ts["d_min"], color="#1f77b4")
        ax.set_ylabel("d_min [m]")
        ax.set_ylim(bottom=0)
        ax.set_title("smallest distance between two vehicles", fontsize=10)
        axes.append(ax)
        row += 1
    if failed is not None:
        err = np.sqrt(sum((ts[failed + a] - ts[failed + a + "_cmd"]) ** 2 for a in (".x", ".y", ".z")))
        ax = fig.add_subplot(grid[row, 1])
        ax.plot(ts["t"], err, color="#d62728")
        ax.set_ylabel("[m]")
        ax.set_ylim(bottom=0)
        ax.set_title(f"{failed}: distance from its position command", fontsize=10)
        axes.append(ax)
        ax = fig.add_subplot(grid[row + 1, 1])
        ax.plot(ts["t"], ts[failed + ".z"], color="#2ca02c", label="z")
        ax.plot(ts["t"], ts[failed + ".z_cmd"], color="#000000", ls="--", lw=1, label="command")
        ax.set_ylabel("z [m]")
        ax.set_title(f"{failed}: height", fontsize=10)
        ax.legend(fontsize=8)
        axes.append(ax)
    for ax in axes:
        ax.grid(color="#e0e0e0")
        ax.set_xlabel("t [s]")
        if t_fail is not None:
            ax.axvline(t_fail, color="#cc0000", ls="--", lw=1.2)
    return _save(fig, path)


def plot_comparison(comparison, path=None):
    """A comparison: each run's trajectories from above, d_min(t) and the failed vehicle's distance from its
    command overlaid, and the table's headline figures as bars (``raven plot`` of a compare folder)."""
    labels = comparison.labels
    runs = comparison.runs
    first = runs[labels[0]]
    formation = "d_min" in first.columns
    room, obstacles = _scenario_shapes(first.summary)
    n = len(labels)
    cols = n if n <= 4 else 3
    fig = _figure(4.2 * cols, 13)
    grid = fig.add_gridspec(3, cols, height_ratios=[1.25, 1, 1])
    fig.suptitle(f"{comparison.scenario}: {n} runs compared (the failed vehicle bold after its failure; "
                 "red dashes: the failure)")
    half = _half([runs[label] for label in labels], obstacles)
    for k, label in enumerate(labels[:cols]):
        _trajectories(fig.add_subplot(grid[0, k]), runs[label], room, obstacles,
                      f"{label}\n{_swarm_line(runs[label].summary)}", half)
    veh = _vehicles(first.columns)
    failed, t_fail = _failed(first.summary, veh)
    ax_t = fig.add_subplot(grid[1, :])
    for k, label in enumerate(labels):
        ts = _series(runs[label])
        if formation:
            ax_t.plot(ts["t"], ts["d_min"], color=RUN_COLOURS[k % 8], lw=1.6, label=label)
        else:
            err = np.sqrt(sum((ts[failed + a] - ts[failed + a + "_cmd"]) ** 2 for a in (".x", ".y", ".z")))
            ax_t.plot(ts["t"], err, color=RUN_COLOURS[k % 8], lw=1.6, label=label)
        for e in _events(runs[label].summary, "collision"):
            # On d_min's axis, only the collisions of two vehicles (the detail names the other in parentheses).
            if not formation or any(f"({v})" in e.get("detail", "") for v in veh):
                ax_t.plot(e["t_s"], 0, marker="X", ms=11, color=RUN_COLOURS[k % 8], ls="", clip_on=False)
    ax_t.set_ylabel("d_min [m]" if formation else f"{failed}: |p - p_cmd| [m]")
    ax_t.set_title("smallest distance between two vehicles, runs overlaid (X: two vehicles collided in that run)"
                   if formation
                   else f"{failed}: distance from its command, runs overlaid", fontsize=10)
    ax_t.set_ylim(bottom=0)
    ax_t.set_xlabel("t [s]")
    ax_t.grid(color="#e0e0e0")
    ax_t.legend(fontsize=8, ncol=min(n, 4))
    if t_fail is not None:
        ax_t.axvline(t_fail, color="#cc0000", ls="--", lw=1.2)
    wide = comparison.wide()
    figures = [f for f in ("d_min", "departure radius", "vehicle collisions", "obstacle collisions",
                           "tracking error (norm.)", "formation error (norm.)") if f in wide.columns]
    if not figures:
        figures = [f for f in wide.columns if wide[f].notna().any()][:cols]
    sub = grid[2, :].subgridspec(1, len(figures))
    for j, f in enumerate(figures):
        ax = fig.add_subplot(sub[0, j])
        values = [wide.loc[label, f] for label in labels]
        x = np.arange(len(labels))
        ax.bar(x, [0 if v != v else v for v in values], color=[RUN_COLOURS[k % 8] for k in range(len(labels))])
        for xi, v in zip(x, values):
            ax.annotate("absent" if v != v else f"{v:.3g}", (xi, 0 if v != v else v), ha="center", va="bottom",
                        fontsize=8)
        ax.set_xticks(x, labels, rotation=35, ha="right", fontsize=8)
        hint = (" (larger: safer)" if f == "d_min" else
                " (smaller: better)" if ("error" in f or "collisions" in f or f == "departure radius") else "")
        ax.set_title(f + hint, fontsize=9)
        finite = [v for v in values if v == v]
        ax.set_ylim(0, 1.25 * max(finite) if finite and max(finite) > 0 else 1)
        ax.grid(axis="y", color="#e0e0e0")
    return _save(fig, path)


def _class_of(row):
    if row["status"] != "ok":
        return "not flown to its end"
    for cls, col in CLASS_COLUMNS:
        if col in row and row[col] == row[col] and row[col] > 0:
            return cls
    if row.get("failed_vehicle_down", 0) == 1:
        return "failed vehicle down"
    return "none"


def plot_sweep(sweep, path=None):
    """A theta_fail sweep: d_min, the departure radius and each mission's collision class against
    theta_fail, a curve per inner/outer pair, a column per loss (``raven plot`` of a sweep folder)."""
    rows = sweep.rows.copy()
    if rows["theta_fail_rad"].isna().all():
        raise ValueError("raven: the sweep has no theta_fail axis: nothing to draw against theta_fail")
    rows["loss_key"] = rows["loss"].fillna(-1.0)
    losses = list(dict.fromkeys(rows["loss_key"]))
    combos = list(dict.fromkeys(rows["combo"].fillna("scenario")))
    rows["combo"] = rows["combo"].fillna("scenario")
    rows["class"] = [_class_of(r) for _, r in rows.iterrows()]
    fig = _figure(max(8, 6.5 * len(losses)), 10)
    grid = fig.add_gridspec(3, len(losses), height_ratios=[1, 1, 0.25 + 0.12 * len(combos)])
    fig.suptitle(f"{len(rows)} missions against the failure phase theta_fail, a curve per inner/outer pair\n"
                 "(bi/ai: baseline/adaptive inner loop, bo/ao: baseline/adaptive outer loop; a curve is the mean "
                 "over seeds)")
    ticks = ([-math.pi, -math.pi / 2, 0, math.pi / 2, math.pi], ["-π", "-π/2", "0", "π/2", "π"])
    for c, loss in enumerate(losses):
        sub = rows[rows["loss_key"] == loss]
        title = "the scenario's loss" if loss < 0 else f"{100 * loss:.0f}% loss (lambda = {1 - loss:.2f} left)"
        for r, (col, what) in enumerate((("d_min_m", "d_min [m]"), ("departure_radius_m", "departure radius [m]"))):
            ax = fig.add_subplot(grid[r, c])
            for k, combo in enumerate(combos):
                pts = sub[(sub["combo"] == combo) & (sub["status"] == "ok")].groupby("theta_fail_rad")[col].mean()
                ax.plot(pts.index, pts.values, marker="o", ms=3, lw=1.5,
                        color=PAIR_COLOURS.get(combo, RUN_COLOURS[(k + 4) % 8]), label=combo)
            ax.set_ylabel(what)
            ax.set_ylim(bottom=0)
            ax.set_xlim(-math.pi, math.pi)
            ax.set_xticks(*ticks)
            ax.grid(color="#e0e0e0")
            ax.set_title((title + "\n" if r == 0 else "") + ("smallest distance between two vehicles" if r == 0 else
                                                             "the failed vehicle's largest distance from its slot"),
                         fontsize=10)
            ax.legend(fontsize=8)
        ax = fig.add_subplot(grid[2, c])
        for cls, colour, marker, size in CLASS_STYLES:
            pts = sub[sub["class"] == cls]
            ax.scatter(pts["theta_fail_rad"], [combos.index(x) for x in pts["combo"]], c=colour, marker=marker,
                       s=size, label=cls if c == 0 else None)
        ax.set_yticks(range(len(combos)), combos)
        ax.set_ylim(-0.6, len(combos) - 0.4)
        ax.set_xlim(-math.pi, math.pi)
        ax.set_xticks(*ticks)
        ax.set_xlabel("theta_fail [rad] (0 = +x, counter-clockwise)")
        ax.set_title("collision class of each mission (grey dot: none)", fontsize=10)
        ax.grid(axis="y", color="#e0e0e0")
        if c == 0:
            ax.legend(fontsize=7, ncol=5, loc="upper center", bbox_to_anchor=(0.5, -0.35))
    return _save(fig, path)
