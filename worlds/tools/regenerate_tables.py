#!/usr/bin/env python3
"""Regenerates the result tables in Raven's documents from the binary.

A table in a Markdown file is generated when it sits between

    <!-- generated: compare worlds/x.yaml --inner baseline,mrac -->
    ...
    <!-- end generated -->

The text after "generated:" is a `raven` command line (without the binary,
`--out` and `-q`, which this script adds). The block is replaced by the
command's compare.md (a `sweep` command's regions.md), so a document's
tables are always what the binary it was regenerated with prints. A block
`<!-- generated: script worlds/tools/X.py ARGS -->` is replaced by what that
script prints to stdout, run with `--raven BIN` added. Run from the
repository root after a build:

    python3 worlds/tools/regenerate_tables.py                 # the default documents
    python3 worlds/tools/regenerate_tables.py --check         # exit 1 if any table would change
    python3 worlds/tools/regenerate_tables.py vehicles/INNER_LOOPS.md --bin build/raven
"""
import argparse
import pathlib
import re
import shlex
import subprocess
import sys
import tempfile

DEFAULT_DOCS = ["vehicles/INNER_LOOPS.md", "worlds/SWARM.md", "worlds/SWEEP.md"]
BLOCK = re.compile(r"(<!-- generated: (?P<cmd>.+?) -->\n)(?P<body>.*?)(<!-- end generated -->)", re.S)


def run_table(binary, cmd):
    words = shlex.split(cmd)
    if words[0] == "script":
        args = [sys.executable] + words[1:] + ["--raven", binary]
        done = subprocess.run(args, capture_output=True, text=True)
        if done.returncode != 0:
            sys.exit(f"regenerate_tables: `{' '.join(args)}` failed (exit {done.returncode}): {done.stderr.strip()}")
        return done.stdout
    with tempfile.TemporaryDirectory() as out:
        args = [binary] + words + ["-q", "--out", out]
        done = subprocess.run(args, capture_output=True, text=True)
        name = "regions.md" if words[0] == "sweep" else "compare.md"
        table = pathlib.Path(out, name)
        if not table.exists():
            sys.exit(f"regenerate_tables: `{' '.join(args)}` wrote no {name} (exit {done.returncode}): "
                     f"{done.stderr.strip()}")
        text = table.read_text()
        # A run the watchdog stopped is part of the result: keep its line with the table.
        notes = [l for l in done.stderr.splitlines() if "numerical fault" in l]
        if notes:
            text += "\n" + "\n".join("> " + re.sub(r"/tmp/\S+", "...", l) for l in notes) + "\n"
        return text


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("docs", nargs="*", default=DEFAULT_DOCS)
    ap.add_argument("--bin", default="build/raven")
    ap.add_argument("--check", action="store_true", help="change nothing; exit 1 if a table differs")
    a = ap.parse_args()
    stale = []
    for doc in a.docs:
        path = pathlib.Path(doc)
        text = path.read_text()

        def replace(m):
            print(f"{doc}: raven {m.group('cmd')}", file=sys.stderr)
            body = run_table(a.bin, m.group("cmd"))
            if body != m.group("body"):
                stale.append(f"{doc}: {m.group('cmd')}")
            return m.group(1) + body + m.group(4)

        new = BLOCK.sub(replace, text)
        if not a.check and new != text:
            path.write_text(new)
    if stale:
        print(("stale tables:\n  " if a.check else "regenerated:\n  ") + "\n  ".join(stale), file=sys.stderr)
    return 1 if (a.check and stale) else 0


if __name__ == "__main__":
    sys.exit(main())
