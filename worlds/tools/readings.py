#!/usr/bin/env python3
"""The selectable readings of chapter 5 side by side: one world, one law, each
reading of the thesis that Raven makes selectable, as a Markdown table.

    python3 worlds/tools/readings.py worlds/ch5_altitude_regulation.yaml --raven build/raven

Columns: the default (controller.cmrac_form: ch4, reference_model: auto, which
is (3.11) for CMRAC, dead_zone: measured), then one reading changed at a time.
Rows: figures from the run's compare.md. regenerate_tables.py runs this as a
`script` block.
"""
import argparse
import pathlib
import subprocess
import sys
import tempfile

READINGS = [
    ("CMRAC default", "cmrac", []),
    ("CMRAC, ch. 5 form (5.1)-(5.3)", "cmrac", ["cmrac_form=ch5"]),
    ("CMRAC, delayed model (4.33)", "cmrac", ["reference_model=delayed"]),
    ("CMRAC, one dead-zone", "cmrac", ["dead_zone=uniform"]),
    ("MRAC default", "mrac", []),
    ("MRAC, one dead-zone", "mrac", ["dead_zone=uniform"]),
    ("baseline", "baseline", []),
]
ROWS = ["altitude drop", "error norm before failure", "error norm transient", "error norm after",
        "error norm total", "time at actuator limits", "control power at 10 Hz", "health estimate (final)"]


def figures(raven, world, law, sets):
    with tempfile.TemporaryDirectory() as out:
        args = [raven, "compare", world, "--inner", law, "-q", "--out", out]
        for s in sets:
            args += ["--set", f"vehicles.0.controller.{s}"]
        done = subprocess.run(args, capture_output=True, text=True)
        md = pathlib.Path(out, "compare.md")
        if not md.exists():
            sys.exit(f"readings: `{' '.join(args)}` failed (exit {done.returncode}): {done.stderr.strip()}")
        rows = {}
        for line in md.read_text().splitlines():
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if len(cells) >= 3:
                rows[cells[0]] = (cells[1], cells[2])
        return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("world")
    ap.add_argument("--raven", default="build/raven")
    a = ap.parse_args()
    cols = [(label, figures(a.raven, a.world, law, sets)) for label, law, sets in READINGS]
    print("| " + pathlib.Path(a.world).stem + " | unit | " + " | ".join(c[0] for c in cols) + " |")
    print("|---|---|" + "---:|" * len(cols))
    for r in ROWS:
        unit = next((c[1][r][0] for c in cols if r in c[1]), "")
        print(f"| {r} | {unit} | " + " | ".join(c[1].get(r, ("", "-"))[1] for c in cols) + " |")


if __name__ == "__main__":
    main()
