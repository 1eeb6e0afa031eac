#!/usr/bin/env python3
"""How fast raven view's page opens and draws in headless Chromium (software
rendering, SwiftShader, as on a machine without a GPU). Not a test: it
prints figures, with the machine's load average beside them.

  python3 worlds/view/bench/view_bench.py [--raven build/raven] [--work DIR] [--seconds S] [--only NAME,...]

Flies, writes the page of and measures:
  f64      the default world with formation.vehicles=64 on a circle of
           14.06 m (1.38 m between neighbours, as raven bench's missions),
           0.6 m/s along it, in a 33 m room, q1 losing half of rotor 3 at
           10 s; 30 s
  default  the default world's run (3 vehicles, 30 s)
  compare  the default world's compare (3 runs side by side)
For each: the time `raven view` takes, the page's data (MB), the time from
navigation until the page is ready (its data loaded, the scene built, and
10 frames of its animation loop run; wall clock from the navigation; beside
it the page's own performance.now() when it said it was ready), and the frames
per second while it plays (requestAnimationFrame callbacks counted in the
page over --seconds, default 5; headless Chromium calls it at most 60 times
a second). The browser opens one page first (printed as the warm-up): a
browser's first page also pays for starting its renderer and GPU processes.
"""
import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "..", "tests", "view"))
import test_view  # noqa: E402  (its Browser: chromedriver over WebDriver)

F64 = ["formation.vehicles=64", "formation.radius=14.06", "formation.omega=0.04267", "room.size=[33, 33, 4]",
       "failures=[{vehicle: q1, rotor: 3, lambda: 0.5, time: 10}]"]


def load():
    with open("/proc/loadavg") as f:
        return " ".join(f.read().split()[:3])


def size_mb(folder):
    total = 0
    for root, _, files in os.walk(os.path.join(folder, "data")):
        total += sum(os.path.getsize(os.path.join(root, f)) for f in files)
    return total / 1e6


def measure(browser, page, label, seconds):
    browser.s("POST", "/url", {"url": "about:blank"})
    load0 = load()
    t0 = time.time()
    browser.s("POST", "/url", {"url": test_view.file_url(page)})
    # Ready: the page says so and its animation loop has run 10 frames (the
    # first frames are on the screen, not only their calls made; a page whose
    # browser is still busy drawing it, e.g. its plots, runs no frame).
    browser.wait("return window.raven && raven.ready === true && raven.frames >= 10", timeout=180, poll=0.02)
    ready = time.time() - t0
    timing = browser.js("return raven.timing")
    errors = browser.js("return raven.errors.concat(raven.problems)")
    browser.js("raven.setTime(0); raven.play()")
    f0, p0 = browser.js("return [raven.frames, performance.now()]")
    time.sleep(seconds)
    f1, p1 = browser.js("return [raven.frames, performance.now()]")
    browser.js("raven.pause()")
    fps = (f1 - f0) / ((p1 - p0) / 1000.0)
    gpu = browser.js("return raven.gpu || ''")
    calls = browser.js("return raven.renderInfo ? raven.renderInfo() : null")
    print("%-26s data %5.1f MB, ready in %5.2f s (page: %5.2f s), %5.1f frames/s playing  [load %s .. %s]"
          % (label, size_mb(os.path.dirname(page)), ready, timing.get("shown", float("nan")) / 1000.0, fps, load0,
             load()), flush=True)
    print("  page timing [ms since navigation]:", timing, flush=True)
    print("  renderer:", gpu, "; last frame:", calls, flush=True)
    if errors:
        print("  page errors/problems:", errors, flush=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--raven", default=os.path.join(HERE, "..", "..", "..", "build", "raven"))
    ap.add_argument("--work", default=None)
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--only", default="f64,default,compare")
    ap.add_argument("--page", default=None,
                    help="a folder with another index.html, raven_view.js and raven_view.css to measure (an older page)")
    a = ap.parse_args()
    only = a.only.split(",")
    work = a.work or tempfile.mkdtemp(prefix="raven_view_bench_")
    os.makedirs(work, exist_ok=True)
    raven = os.path.abspath(a.raven)
    cases = []
    if "f64" in only:
        cases.append(("f64", "64 vehicles, 30 s", ["run", "default"] + sum((["--set", s] for s in F64), [])))
    if "default" in only:
        cases.append(("default", "default world's run", ["run", "default"]))
    if "compare" in only:
        cases.append(("compare", "default compare (3 runs)", ["compare", "default"]))
    print("load average at start:", load(), flush=True)
    for name, _, cmd in cases:
        out = os.path.join(work, name)
        if not os.path.isfile(os.path.join(out, "summary.json" if cmd[0] == "run" else "compare.csv")):
            t0 = time.time()
            subprocess.run([raven] + cmd + ["--out", out, "--quiet"], check=True, stdout=subprocess.DEVNULL)
            print("flew %s in %.1f s" % (name, time.time() - t0), flush=True)
        load0 = load()
        t0 = time.time()
        subprocess.run([raven, "view", out], check=True, stdout=subprocess.DEVNULL)
        print("raven view %-8s %5.2f s  [load %s]" % (name, time.time() - t0, load0), flush=True)
        if a.page:
            for f in ("index.html", "raven_view.js", "raven_view.css"):
                shutil.copy(os.path.join(a.page, f), os.path.join(out, "view", f))
    browser = test_view.Browser()
    try:
        # The browser's first page pays for its renderer process, V8 and the
        # GPU process's first shaders: measured once, printed, not counted.
        measure(browser, os.path.join(work, cases[-1][0], "view", "index.html"), "(warm-up: first page)", 1.0)
        for name, label, _ in cases:
            measure(browser, os.path.join(work, name, "view", "index.html"), label, a.seconds)
    finally:
        browser.close()
    print("load average at end:", load(), flush=True)


if __name__ == "__main__":
    main()
