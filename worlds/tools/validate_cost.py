#!/usr/bin/env python3
"""What `raven validate` costs: every built-in world with every inner loop.

`validate` of any built-in world with any law should take under 1 s and
200 MB. For each world in worlds/*.yaml and each law, this sets the
law on every listed vehicle (`--set vehicles.I.controller.type=LAW`) and
runs `raven validate` under /usr/bin/time, one at a time, printing wall
time, CPU time (user + system) and peak memory, then the largest of each.

The adaptive laws size their dead-zones (3.19) from a 303 s hover
(worlds/sim/hover_noise.cpp), kept in raven's cache on disk
(engine/disk_cache.h). `--cold` runs with RAVEN_CACHE_DIR=off, so every run
flies its hover; by default a fresh cache folder is used, so the first run
of each distinct vehicle flies it and the others read it (the table marks
which runs were cold).

usage: /usr/bin/python3 worlds/tools/validate_cost.py [--raven build/raven] [--cold]
(PyYAML from Debian's python3-yaml, as the other tools.)
"""
import argparse
import glob
import os
import subprocess
import sys
import tempfile
import time

import yaml

LAWS = ["baseline", "mrac", "cmrac", "apc", "bgf", "capc", "tdr"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--raven", default="build/raven")
    ap.add_argument("--cold", action="store_true", help="no cache: every adaptive run flies its hover")
    a = ap.parse_args()
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    cache = tempfile.mkdtemp(prefix="raven_validate_cost_")
    env = dict(os.environ, RAVEN_CACHE_DIR="off" if a.cold else cache)
    worst = [0.0, 0.0, 0.0]
    print(f"{'world':30s} {'law':8s} {'wall s':>7s} {'cpu s':>6s} {'MB':>5s}  hover")
    for w in sorted(glob.glob(os.path.join(root, "worlds", "*.yaml"))):
        with open(w) as f:
            vs = (yaml.safe_load(f) or {}).get("vehicles") or []
        n = max(len(vs) if isinstance(vs, list) else 1, 1)
        for law in LAWS:
            sets = []
            for i in range(n):
                sets += ["--set", f"vehicles.{i}.controller.type={law}"]
            before = set(os.listdir(cache))
            t0 = time.time()
            p = subprocess.run(["/usr/bin/time", "-f", "%U %S %M", a.raven, "validate", w] + sets,
                               capture_output=True, text=True, env=env)
            wall = time.time() - t0
            if p.returncode != 0:
                sys.exit(f"{w} {law}: validate failed: {p.stderr.strip()}")
            u, s, kb = p.stderr.strip().splitlines()[-1].split()
            cpu, mb = float(u) + float(s), int(kb) / 1024
            flew = "flown" if (a.cold and law != "baseline") or set(os.listdir(cache)) - before else ""
            print(f"{os.path.basename(w):30s} {law:8s} {wall:7.2f} {cpu:6.2f} {mb:5.0f}  {flew}", flush=True)
            worst = [max(worst[0], wall), max(worst[1], cpu), max(worst[2], mb)]
    print(f"largest: wall {worst[0]:.2f} s, cpu {worst[1]:.2f} s, {worst[2]:.0f} MB")


if __name__ == "__main__":
    main()
