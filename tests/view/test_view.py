"""raven view's pages in a real browser: headless Chromium driven through
chromedriver's WebDriver HTTP API (standard library only).

The default world's compare and a small sweep are flown once for the module;
each page is opened as a browser would, the vehicles' drawn positions at a
scrubbed time are read back from the page (window.raven) and checked against
the runs' timeseries.csv, a sweep point is clicked and its replay checked the
same way, and bad folders must give a message in the terminal and in the page.
Screenshots go to $RAVEN_VIEW_SHOTS (default: a folder beside the outputs)
for a human to look at.

Environment: RAVEN_BIN (the raven binary), RAVEN_VIEW_WORK (scratch folder),
CHROMIUM, CHROMEDRIVER (default /usr/bin/chromium, /usr/bin/chromedriver).
"""
import base64
import bisect
import csv
import json
import os
import shutil
import signal
import socket
import subprocess
import tempfile
import time
import unittest
import urllib.error
import urllib.request

RAVEN = os.environ.get("RAVEN_BIN", "raven")
CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")
CHROMEDRIVER = os.environ.get("CHROMEDRIVER", "/usr/bin/chromedriver")
WORK = os.environ.get("RAVEN_VIEW_WORK") or tempfile.mkdtemp(prefix="raven_view_")
SHOTS = os.environ.get("RAVEN_VIEW_SHOTS") or os.path.join(WORK, "screenshots")


def raven(*args, check=True):
    r = subprocess.run([RAVEN, *args], capture_output=True, text=True, timeout=300)
    if check and r.returncode != 0:
        raise AssertionError("raven %s: exit %d\n%s%s" % (" ".join(args), r.returncode, r.stdout, r.stderr))
    return r


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Browser:
    """One headless Chromium session over chromedriver's W3C WebDriver API."""

    ARGS = ["--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--window-size=1400,900",
            "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist",
            "--no-first-run", "--disable-extensions"]

    def __init__(self, extra_args=()):
        self.port = free_port()
        self.driver = subprocess.Popen([CHROMEDRIVER, "--port=%d" % self.port], stdout=subprocess.DEVNULL,
                                       stderr=subprocess.DEVNULL)
        self.base = "http://127.0.0.1:%d" % self.port
        for _ in range(100):
            try:
                self._call("GET", "/status")
                break
            except (urllib.error.URLError, ConnectionError):
                time.sleep(0.1)
        caps = {"capabilities": {"alwaysMatch": {
            "browserName": "chrome",
            "goog:chromeOptions": {"binary": CHROMIUM, "args": self.ARGS + list(extra_args)},
            "goog:loggingPrefs": {"browser": "ALL"}}}}
        self.session = self._call("POST", "/session", caps)["sessionId"]

    def _call(self, method, path, body=None):
        data = json.dumps(body).encode() if body is not None else None
        req = urllib.request.Request(self.base + path, data=data, method=method,
                                     headers={"Content-Type": "application/json"})
        try:
            with urllib.request.urlopen(req, timeout=120) as r:
                return json.loads(r.read().decode())["value"]
        except urllib.error.HTTPError as e:
            raise AssertionError("webdriver %s %s: %s" % (method, path, e.read().decode()[:2000]))

    def s(self, method, path, body=None):
        return self._call(method, "/session/%s%s" % (self.session, path), body)

    def open(self, url):
        self.logs()  # drop the previous page's console
        t0 = time.time()
        self.s("POST", "/url", {"url": url})
        self.wait("return window.raven && window.raven.ready === true")
        print("opened %s in %.2f s" % (url, time.time() - t0), flush=True)

    def js(self, script, *args):
        return self.s("POST", "/execute/sync", {"script": script, "args": list(args)})

    def wait(self, condition, timeout=30.0, poll=0.1):
        t0 = time.time()
        while time.time() - t0 < timeout:
            try:
                if self.js(condition):
                    return True
            except AssertionError:
                pass  # the page is between two documents
            time.sleep(poll)
        raise AssertionError("timed out waiting for: " + condition)

    def logs(self):
        return self.s("POST", "/se/log", {"type": "browser"})

    def click(self, css):
        el = self.s("POST", "/element", {"using": "css selector", "value": css})
        eid = list(el.values())[0]
        self.s("POST", "/element/%s/click" % eid, {})

    def screenshot(self, name):
        os.makedirs(SHOTS, exist_ok=True)
        path = os.path.join(SHOTS, name + ".png")
        with open(path, "wb") as f:
            f.write(base64.b64decode(self.s("GET", "/screenshot")))
        return path

    def close(self):
        try:
            self._call("DELETE", "/session/" + self.session)
        finally:
            self.driver.terminate()
            self.driver.wait(timeout=10)


def file_url(path):
    return "file://" + os.path.abspath(path)


def read_series(run_dir):
    """timeseries.csv as columns of floats."""
    with open(os.path.join(run_dir, "timeseries.csv")) as f:
        rows = list(csv.reader(f))
    head, body = rows[0], rows[1:]
    return {h: [float(r[i]) if r[i] else float("nan") for r in body] for i, h in enumerate(head)}


def at(series, column, t):
    """The column at time t, linear between the rows around it."""
    ts = series["t"]
    i = min(max(bisect.bisect_right(ts, t) - 1, 0), len(ts) - 2)
    f = min(max((t - ts[i]) / (ts[i + 1] - ts[i]), 0.0), 1.0)
    return series[column][i] + f * (series[column][i + 1] - series[column][i])


def first_failure(run_dir):
    with open(os.path.join(run_dir, "summary.json")) as f:
        s = json.load(f)
    ts = [e["t_s"] for e in s.get("events", []) if e.get("kind") == "failure"]
    return min(ts) if ts else None


# Drawn positions are interpolated between the page's rows (at most 30 per
# second) and stored in millimetres: within 2 mm of the full-rate time series,
# while a shift of one 100 Hz row moves a vehicle flying 0.6 m/s by 6 mm.
TOLERANCE_M = 2e-3

browser = None
COMPARE = os.path.join(WORK, "compare")
SWEEP = os.path.join(WORK, "sweep")


def B():
    """The module's browser, started when a test first needs it."""
    global browser
    if browser is None:
        for tool in (CHROMIUM, CHROMEDRIVER):
            if not os.access(tool, os.X_OK):
                raise AssertionError(tool + " not found: apt-get install chromium chromium-driver (.ci/install-deps)")
        browser = Browser()
    return browser


def tearDownModule():
    if browser:
        B().close()


class Fly(unittest.TestCase):
    """The outputs the pages show, flown afresh by this build: the default
    world's compare (baseline, mrac, cmrac) and a sweep of four phases and
    two loop pairs."""

    def test_fly(self):
        shutil.rmtree(WORK, ignore_errors=True)
        os.makedirs(WORK)
        raven("compare", "default", "--out", COMPARE, "--quiet")
        raven("sweep", "default", "--theta-fail", "-3.14159:3.14159:4", "--combos", "bi-bo,ai-ao", "--after-failure", "3",
              "--out", SWEEP, "--quiet", "--no-plot")
        self.assertTrue(os.path.isfile(os.path.join(COMPARE, "compare.csv")))
        self.assertTrue(os.path.isfile(os.path.join(SWEEP, "runs.csv")))


class Compare(unittest.TestCase):
    """The default world's compare: every run on the failure-aligned clock."""

    @classmethod
    def setUpClass(cls):
        r = raven("view", COMPARE)
        cls.page = os.path.join(COMPARE, "view", "index.html")
        assert "wrote " + cls.page in r.stdout, r.stdout
        B().open(file_url(cls.page))

    def test_loads_without_console_errors(self):
        logs = B().logs()
        severe = [l["message"] for l in logs if l.get("level") == "SEVERE"]
        self.assertEqual(severe, [])
        self.assertEqual(B().js("return raven.errors"), [])
        self.assertEqual(B().js("return raven.problems"), [])
        self.assertEqual(B().js("return raven.kind"), "compare")
        self.assertTrue(B().js("return document.getElementById('problems').hidden"))
        # The 3D view was drawn: frames rendered and a WebGL context present.
        B().wait("return raven.frames > 3")

    def test_drawn_positions_match_the_time_series_at_a_scrubbed_time(self):
        labels = B().js("return raven.runs.map(r => r.label)")
        self.assertGreaterEqual(len(labels), 2)
        dirs = [os.path.join(COMPARE, l.replace("/", "-")) for l in labels]
        fails = [first_failure(d) for d in dirs]
        self.assertTrue(all(f is not None for f in fails))
        series = [read_series(d) for d in dirs]
        for tau in (0.0, 7.31, min(fails) + 1.234):
            # Through the page's slider, as a user scrubs.
            B().js("const s = document.getElementById('scrub'); s.value = arguments[0];"
                       "s.dispatchEvent(new Event('input'));", tau)
            drawn = B().js("return raven.drawn()")
            self.assertAlmostEqual(B().js("return raven.time"), tau, places=6)
            for k, run in enumerate(drawn):
                # The clock is aligned on the failure: run k shows tau plus
                # the lag of its failure behind the earliest one.
                t = min(tau + fails[k] - min(fails), series[k]["t"][-1])
                self.assertAlmostEqual(run["time"], t, places=3, msg=run["label"])
                for v in run["vehicles"]:
                    for c in "xyz":
                        self.assertAlmostEqual(v[c], at(series[k], v["name"] + "." + c, t), delta=TOLERANCE_M,
                                               msg="%s %s.%s at t = %.3f" % (run["label"], v["name"], c, t))
        B().screenshot("compare_side_by_side")

    def test_a_failure_mark_jumps_to_the_failure(self):
        B().js("raven.setTime(0)")
        B().click("#marks div[data-kind='failure']")
        dirs = [os.path.join(COMPARE, l.replace("/", "-")) for l in B().js("return raven.runs.map(r => r.label)")]
        earliest = min(first_failure(d) for d in dirs)
        self.assertAlmostEqual(B().js("return raven.time"), earliest, places=6)
        B().js("document.getElementById('mode').value = 'overlay';"
                   "document.getElementById('mode').dispatchEvent(new Event('change'));"
                   "document.getElementById('camera').value = 'follow:q1';"
                   "document.getElementById('camera').dispatchEvent(new Event('change'));"
                   "raven.setTime(raven.time + 2.5)")
        B().wait("return raven.frames > 0")
        time.sleep(0.3)
        self.assertEqual(B().js("return raven.errors"), [])
        B().screenshot("compare_overlaid_follow_q1")
        B().js("document.getElementById('mode').value = 'side';"
                   "document.getElementById('mode').dispatchEvent(new Event('change'));"
                   "document.getElementById('camera').value = 'free';"
                   "document.getElementById('camera').dispatchEvent(new Event('change'))")

    def test_plot_cursors_follow_the_clock_and_a_click_on_a_plot_sets_it(self):
        B().js("raven.setTime(0)")
        for tau in (3.0, 12.5, 21.75):
            B().js("raven.setTime(arguments[0])", tau)
            cursors = B().js("return raven.plotCursors()")
            self.assertGreaterEqual(len(cursors), 3)
            for c in cursors:  # a cursor is a whole pixel: within a pixel's worth of time
                self.assertAlmostEqual(c["time"], tau, delta=B().js("return raven.duration") / 300, msg=c["title"])
        # A click a quarter of the way along the first plot's time axis.
        t = B().js("const c = document.querySelector('#plots .plot .cursor'), r = c.getBoundingClientRect();"
                   "const p = raven.plotCursors()[0];"
                   "c.dispatchEvent(new MouseEvent('click', {clientX: r.left + 44 + 0.25 * (r.width - 50), clientY: r.top + 40, bubbles: true}));"
                   "return raven.time")
        self.assertAlmostEqual(t, 0.25 * B().js("return raven.duration"), delta=B().js("return raven.duration") / 100)

    def test_the_propwash_region_is_drawn_when_asked(self):
        B().js("raven.setTime(5.0)")
        self.assertTrue(all(r["propwash"] is None for r in B().js("return raven.drawn()")))
        B().js("document.getElementById('propwash').checked = true;"
               "document.getElementById('propwash').dispatchEvent(new Event('change'))")
        try:
            for run in B().js("return raven.drawn()"):
                # A region under each rotor of each vehicle, from the rotors down to the floor.
                self.assertEqual(run["propwash"]["regions"], 4 * len(run["vehicles"]), run["label"])
                top = max(v["z"] for v in run["vehicles"])
                self.assertAlmostEqual(run["propwash"]["z_min"], 0.0, delta=0.1)
                self.assertLess(run["propwash"]["z_max"], top + 0.1)
                self.assertGreater(run["propwash"]["z_max"], top - 0.1)
            self.assertEqual(B().js("return raven.errors"), [])
        finally:
            B().js("document.getElementById('propwash').checked = false;"
                   "document.getElementById('propwash').dispatchEvent(new Event('change'))")

    def test_the_table_and_plots_are_shown(self):
        rows = B().js("return document.querySelectorAll('#table tr').length")
        with open(os.path.join(COMPARE, "compare.csv")) as f:
            figures = {(r["figure"], r["vehicle"]) for r in csv.DictReader(f)}
        self.assertEqual(rows, len(figures) + 1)  # a row per figure, and the header
        self.assertGreaterEqual(B().js("return document.querySelectorAll('#plots .plot').length"), 3)


def hex_colour(css):
    """'rgb(r, g, b)' or '#rrggbb' as '#rrggbb'."""
    css = css.strip().lower()
    if css.startswith("#"):
        return css
    r, g, b = (int(float(x)) for x in css[css.index("(") + 1:css.index(")")].split(",")[:3])
    return "#%02x%02x%02x" % (r, g, b)


class Collisions(unittest.TestCase):
    """Collisions marked with their class, on the timeline and in the 3D
    scene, in one colour per class that the legend names. The baseline run
    of the compare, with collisions of other classes added to its
    summary.json's events beside its own (as Simulation::record_contact
    writes them: kind collision, detail "CLASS (OBJECT)")."""

    ADDED = [(5.0, "q1", "leading (q2)"), (9.5, "q3", "wall (wall)"), (12.25, "q2", "other-wall (wall)"),
             (14.0, "q2", "opposite (q1)")]

    @classmethod
    def setUpClass(cls):
        cls.dir = os.path.join(WORK, "classes")
        shutil.rmtree(cls.dir, ignore_errors=True)
        shutil.copytree(os.path.join(COMPARE, "baseline"), cls.dir, ignore=shutil.ignore_patterns("view"))
        path = os.path.join(cls.dir, "summary.json")
        with open(path) as f:
            summary = json.load(f)
        for t, vehicle, detail in cls.ADDED:
            summary["events"].append({"t_s": t, "vehicle": vehicle, "kind": "collision", "detail": detail})
        summary["events"].sort(key=lambda e: e["t_s"])
        with open(path, "w") as f:
            json.dump(summary, f)
        cls.collisions = [(e["t_s"], e["vehicle"], e["detail"].split(" (")[0]) for e in summary["events"]
                          if e["kind"] == "collision"]
        raven("view", cls.dir)
        B().open(file_url(os.path.join(cls.dir, "view", "index.html")))

    @staticmethod
    def page_class(cls):
        return "other" if cls.startswith("other") else cls

    def legend(self):
        """The legend as drawn: key -> colour."""
        rows = B().js("return [...document.querySelectorAll('#legend3d div[data-key]')].map(d => "
                      "[d.dataset.key, getComputedStyle(d.querySelector('span')).backgroundColor])")
        return {k: hex_colour(c) for k, c in rows}

    def test_timeline_marks_have_their_class_colour_and_legend(self):
        self.assertEqual(B().js("return raven.errors.concat(raven.problems)"), [])
        marks = B().js("return [...document.querySelectorAll('#marks div.collision')].map(m => "
                       "[parseFloat(m.dataset.t), m.dataset.class, getComputedStyle(m).backgroundColor])")
        legend = self.legend()
        # A mark per collision (none of them at the same moment), at its time, with its class.
        self.assertEqual(sorted((round(t, 6), c) for t, c, _ in marks),
                         sorted((round(t, 6), self.page_class(c)) for t, _, c in self.collisions))
        # Its colour is its class's in the legend, and the legend names exactly the classes there are.
        for t, c, colour in marks:
            self.assertEqual(hex_colour(colour), legend["collision:" + c], "%s at %.2f" % (c, t))
        classes = {self.page_class(c) for _, _, c in self.collisions}
        self.assertEqual({k for k in legend if k.startswith("collision:")}, {"collision:" + c for c in classes})
        self.assertEqual(len({legend["collision:" + c] for c in classes}), len(classes), legend)
        # The events list says each collision's class.
        items = B().js("return [...document.querySelectorAll('#events li')].map(li => li.textContent)")
        for t, vehicle, c in self.collisions:
            self.assertTrue(any(("collision %s at %.2f s" % (vehicle, t)) in li and c in li for li in items), (t, c, items))

    def test_scene_rings_are_where_the_vehicle_was_in_its_class_colour(self):
        legend = self.legend()
        series = read_series(self.dir)
        for t, vehicle, c in self.collisions:
            B().js("raven.setTime(arguments[0])", t - 0.05)
            (before,) = B().js("return raven.drawn()")
            self.assertFalse(any(abs(m["t"] - t) < 1e-9 for m in before["marks"]), (t, before["marks"]))
            B().js("raven.setTime(arguments[0])", t + 0.5)
            (after,) = B().js("return raven.drawn()")
            ring = [m for m in after["marks"] if abs(m["t"] - t) < 1e-9 and m["vehicle"] == vehicle]
            self.assertEqual(len(ring), 1, (t, after["marks"]))
            self.assertEqual(ring[0]["colour"], legend["collision:" + self.page_class(c)])
            for axis in "xyz":
                self.assertAlmostEqual(ring[0][axis], at(series, vehicle + "." + axis, t), delta=TOLERANCE_M)
        # Two rings at once: the wall's and the other-wall's (9.5 s and 12.25 s, each shown 5 s).
        B().js("raven.setTime(13.0)")
        (run,) = B().js("return raven.drawn()")
        self.assertGreaterEqual(len({m["colour"] for m in run["marks"]}), 2, run["marks"])
        B().js("document.getElementById('camera').value = 'birdseye';"
               "document.getElementById('camera').dispatchEvent(new Event('change'))")
        time.sleep(0.3)
        self.assertEqual(B().js("return raven.errors"), [])
        B().screenshot("collisions_by_class")


class Sweep(unittest.TestCase):
    """A small sweep served on 127.0.0.1: a click on a point flies it and opens its replay."""

    @classmethod
    def setUpClass(cls):
        shutil.rmtree(os.path.join(SWEEP, "points"), ignore_errors=True)
        cls.server = subprocess.Popen([RAVEN, "view", SWEEP, "--serve", "--port", "0"], stdout=subprocess.PIPE,
                                      stderr=subprocess.PIPE, text=True)
        cls.url = None
        for line in cls.server.stdout:
            if line.startswith("serving "):
                cls.url = line.split()[1]
                break
        assert cls.url and cls.url.startswith("http://127.0.0.1:"), cls.url

    @classmethod
    def tearDownClass(cls):
        if cls.server.poll() is None:
            cls.server.send_signal(signal.SIGTERM)
            cls.server.wait(timeout=20)

    def test_click_a_point_flies_it_and_opens_its_replay(self):
        B().open(self.url)
        self.assertEqual(B().js("return raven.kind"), "sweep")
        with open(os.path.join(SWEEP, "runs.csv")) as f:
            rows = list(csv.DictReader(f))
        self.assertEqual(B().js("return document.querySelectorAll('#map circle.pt').length"), len(rows))
        self.assertEqual([l["message"] for l in B().logs() if l.get("level") == "SEVERE"], [])
        B().screenshot("sweep_map")
        index = rows[-1]["index"]
        B().click("#map circle.pt[data-index='%s']" % index)
        B().wait("return location.pathname.endsWith('/points/%s/view/index.html') && window.raven && "
                     "raven.ready === true" % index, timeout=60)
        point = os.path.join(SWEEP, "points", index)
        self.assertTrue(os.path.isfile(os.path.join(point, "summary.json")))
        self.assertEqual(B().js("return raven.kind"), "run")
        self.assertEqual([l["message"] for l in B().logs() if l.get("level") == "SEVERE"], [])
        series = read_series(point)
        fail = first_failure(point)
        B().js("const s = document.getElementById('scrub'); s.value = arguments[0];"
                   "s.dispatchEvent(new Event('input'));", fail + 0.5)
        (run,) = B().js("return raven.drawn()")
        self.assertAlmostEqual(run["time"], fail + 0.5, places=6)
        for v in run["vehicles"]:
            for c in "xyz":
                self.assertAlmostEqual(v[c], at(series, v["name"] + "." + c, fail + 0.5), delta=TOLERANCE_M)
        # The replayed row is the sweep's: its d_min is runs.csv's.
        with open(os.path.join(point, "summary.json")) as f:
            summary = json.load(f)
        self.assertIn("swarm", summary)
        self.assertAlmostEqual(summary["swarm"]["d_min_m"], float(rows[-1]["d_min_m"]), places=6)
        B().js("document.getElementById('propwash').checked = true;"
                   "document.getElementById('propwash').dispatchEvent(new Event('change'))")
        time.sleep(0.3)
        self.assertEqual(B().js("return raven.errors"), [])
        B().screenshot("sweep_point_replay")
        # The flown point is kept: the map, written again by the server, links
        # its replay, and from file:// too.
        B().click("#back")
        B().wait("return location.pathname.endsWith('/view/index.html') && window.raven && raven.ready === true "
                 "&& raven.kind === 'sweep'")
        self.assertEqual(B().js("return document.querySelectorAll('#map circle.flown').length"), 1)
        self.server.send_signal(signal.SIGTERM)
        self.assertEqual(self.server.wait(timeout=20), 0)
        raven("view", SWEEP)
        B().open(file_url(os.path.join(SWEEP, "view", "index.html")))
        self.assertEqual(B().js("return raven.sweep.points.find(p => p.index == %s).replay" % index),
                         "../points/%s/view/index.html" % index)


class BadFolders(unittest.TestCase):
    """Missing or truncated files: a one-line message in the terminal, and the page says it too."""

    def expect_page_says(self, page, text):
        B().open(file_url(page))
        self.assertFalse(B().js("return document.getElementById('problems').hidden"))
        shown = B().js("return document.getElementById('problems').textContent")
        self.assertIn(text, shown)
        return shown

    def test_not_an_output_folder(self):
        d = os.path.join(WORK, "empty")
        os.makedirs(d, exist_ok=True)
        r = raven("view", d, check=False)
        self.assertEqual(r.returncode, 2)
        self.assertIn("raven: error: " + d + ": no timeseries.csv, summary.json, compare.csv or sweep.json", r.stderr)
        self.expect_page_says(os.path.join(d, "view", "index.html"), "no timeseries.csv")

    def test_a_folder_that_is_not_there_is_one_line_and_nothing_created(self):
        d = os.path.join(WORK, "no_such_folder")
        shutil.rmtree(d, ignore_errors=True)
        r = raven("view", d, check=False)
        self.assertEqual(r.returncode, 2)
        self.assertEqual(r.stderr.strip().count("\n"), 0, r.stderr)
        self.assertIn("raven: error: " + d + ": no such folder", r.stderr)
        self.assertFalse(os.path.exists(d))

    def test_truncated_time_series_and_no_summary(self):
        # A run folder whose time series was cut short while it was written
        # and whose summary.json never was: both said, the complete rows replayed.
        d = os.path.join(WORK, "truncated")
        shutil.rmtree(d, ignore_errors=True)
        src = os.path.join(COMPARE, "baseline")
        shutil.copytree(src, d, ignore=shutil.ignore_patterns("view"))
        os.remove(os.path.join(d, "summary.json"))
        with open(os.path.join(d, "timeseries.csv"), "rb") as f:
            data = f.read()
        lines = data.count(b"\n", 0, len(data) // 2) + 1
        with open(os.path.join(d, "timeseries.csv"), "wb") as f:
            f.write(data[: len(data) // 2])
        r = raven("view", d, check=False)
        self.assertEqual(r.returncode, 2)
        where = os.path.join(d, "timeseries.csv") + ":%d:" % lines
        self.assertIn("raven: error: " + where, r.stderr)
        self.assertIn("raven: error: " + os.path.join(d, "summary.json") + " is missing", r.stderr)
        shown = self.expect_page_says(os.path.join(d, "view", "index.html"), where)
        self.assertIn("cut short", shown)
        self.assertIn("summary.json is missing", shown)
        # The complete rows before the cut are replayed: the last is the line before it.
        self.assertEqual(B().js("return raven.runs.length"), 1)
        self.assertAlmostEqual(B().js("return raven.runs[0].end"), read_series(src)["t"][lines - 3], places=6)
        B().screenshot("bad_truncated_timeseries")

    def test_data_file_removed_after_writing(self):
        d = os.path.join(WORK, "removed")
        shutil.rmtree(d, ignore_errors=True)
        shutil.copytree(os.path.join(COMPARE, "baseline"), d, ignore=shutil.ignore_patterns("view"))
        raven("view", d)
        os.remove(os.path.join(d, "view", "data", "run_0.js"))
        self.expect_page_says(os.path.join(d, "view", "index.html"), "data/run_0.js did not load")


if __name__ == "__main__":
    unittest.main()
