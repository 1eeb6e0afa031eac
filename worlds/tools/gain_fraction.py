#!/usr/bin/env python3
"""Which fraction of the (3.23) adaptive gains each built-in world carries.

For every world and adaptive law, flies the world with the law's gain_scale
(the factor on the default gains, vehicles/inner_loop.h: the gain rule's
fraction of (3.23) where the rule is on, as in every world with a loop
delay; (3.23) itself where a world turns it off) set to each value of
a grid and reports, per value, whether every vehicle flew the whole mission:
`ok`, `down` (a vehicle crashed or ended on the floor) or `fault` (the run
stopped on a numerical fault). Formation worlds are flown with both outer
loops; a value is `ok` only if both fly. The world's other tuning keys
(gamma_Lambda, gamma_c, ...) are kept.

The search the built-in worlds once followed, shown as "search", a measure
now of the margin the default leaves: of the grid values that fly and whose
neighbours on both sides of the grid fly too (the ends of the grid have no
neighbour and are not chosen), so that the setting is a factor of about 3
inside what the world carries in either direction (the failure phases,
seeds and severities one run does not fly get that margin), a world sets
the one with the lowest error norm: the vehicles' total error norms
(sqrt of the integral of |x - x_cmd|^2) summed over the outer loops. Each
cell shows that norm after its verdict. "carries" is the largest value with
every value from it down to the setting `ok`; "search" is that setting;
"world" is what the world file sets (1 when it sets nothing).

vehicles/INNER_LOOPS.md ("Which fraction of (3.23) each world carries")
holds this script's table.

usage: worlds/tools/gain_fraction.py [--raven build/raven] [--laws mrac,apc]
       [--grid 1,0.3,...] [--jobs 2] [worlds/X.yaml ...]
"""
import argparse
import concurrent.futures as cf
import json
import os
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
LAWS = ["mrac", "cmrac", "apc", "bgf", "capc", "tdr"]
GRID = [1.0, 0.3, 0.1, 0.03, 0.01, 0.003, 0.001]


def is_formation(world):
    with open(world) as f:
        return any(line.startswith("formation:") for line in f)


def fly(raven, world, law, scale, outer, tmp):
    out = os.path.join(tmp, "%s_%s_%g_%s" % (os.path.basename(world), law, scale, outer or "-"))
    cmd = [raven, "run", world, "-q", "--out", out,
           "--set", "vehicles.0.controller.type=" + law,
           "--set", "vehicles.0.controller.tuning.%s.gain_scale=%g" % (law, scale)]
    if outer:
        cmd += ["--set", "formation.adaptive=" + ("true" if outer == "adaptive" else "false")]
    p = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    path = os.path.join(out, "summary.json")
    if not os.path.exists(path):
        sys.exit("gain_fraction: %s failed: %s" % (" ".join(cmd), p.stderr.strip()))
    with open(path) as f:
        s = json.load(f)
    if s.get("status") != "ok":
        return "fault", None
    if any(v.get("down") or v.get("crashed") for v in s["vehicles"]):
        return "down", None
    return "ok", sum(v["flight"]["error_norm_total"] for v in s["vehicles"])


def world_setting(world, law):
    with open(world) as f:
        m = re.search(r"^\s+%s:\s*\{[^}]*gain_scale:\s*([0-9.eE+-]+)" % law, f.read(), re.M)
    return float(m.group(1)) if m else 1.0


def rule(grid, cells, errors):
    """(carries, setting) as the module docstring defines them; None when no value qualifies."""
    safe = [i for i in range(1, len(grid) - 1) if cells[i - 1] == cells[i] == cells[i + 1] == "ok"]
    if not safe:
        return None, None
    i = min(safe, key=lambda k: errors[k])
    j = i
    while j > 0 and cells[j - 1] == "ok":
        j -= 1
    return grid[j], grid[i]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("worlds", nargs="*")
    ap.add_argument("--raven", default=os.path.join(ROOT, "build", "raven"))
    ap.add_argument("--laws", default=",".join(LAWS))
    ap.add_argument("--grid", default=",".join("%g" % g for g in GRID))
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    a = ap.parse_args()
    worlds = a.worlds or sorted(os.path.join(ROOT, "worlds", w) for w in os.listdir(os.path.join(ROOT, "worlds"))
                                if w.endswith(".yaml"))
    laws = a.laws.split(",")
    grid = sorted((float(g) for g in a.grid.split(",")), reverse=True)
    with tempfile.TemporaryDirectory() as tmp, cf.ThreadPoolExecutor(a.jobs) as pool:
        jobs = {}
        for w in worlds:
            outers = ["baseline", "adaptive"] if is_formation(w) else [None]
            for law in laws:
                for g in grid:
                    for o in outers:
                        jobs[(w, law, g, o)] = pool.submit(fly, a.raven, w, law, g, o, tmp)
        print("| world | law | " + " | ".join("%g" % g for g in grid) + " | carries | search | world |")
        print("|---|---|" + "---|" * len(grid) + "---:|---:|---:|")
        for w in worlds:
            outers = ["baseline", "adaptive"] if is_formation(w) else [None]
            for law in laws:
                cells, errors = [], []
                for g in grid:
                    res = [jobs[(w, law, g, o)].result() for o in outers]
                    verdicts = [r[0] for r in res]
                    cells.append("fault" if "fault" in verdicts else ("down" if "down" in verdicts else "ok"))
                    errors.append(sum(r[1] for r in res) if cells[-1] == "ok" else None)
                carries, setting = rule(grid, cells, errors)
                shown = [c if e is None else "ok %.3g" % e for c, e in zip(cells, errors)]
                fmt = lambda v: "none" if v is None else "%g" % v
                name = os.path.splitext(os.path.basename(w))[0]
                print("| %s | %s | %s | %s | %s | %g |" % (name, law, " | ".join(shown), fmt(carries), fmt(setting),
                                                        world_setting(w, law)), flush=True)


if __name__ == "__main__":
    main()
